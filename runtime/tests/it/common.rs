//! Shared helpers: the racebike spec, paths, random states, comparisons
//! (`reference::testing`, one copy for the workspace).

pub use reference::testing::*;
