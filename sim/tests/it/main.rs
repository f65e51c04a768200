//! Integration tests of the simulator: coast-down and energy balance,
//! steady turns, the lap plan, the logger's channels, stability, races.

mod circuits;
mod coastdown;
mod cornering;
mod drive_yaw;
mod lapsim;
mod logger;
mod params;
mod race;
mod schedule;
mod stability;
