//! Reuse of one data preparation's intermediate results by a neighbouring
//! one. The error budget prepares the same lap again for every source that
//! moves a channel's zero or the bike's geometry (16 of 45 on the default
//! race), and each moved preparation differs from the nominal one in one
//! input or two. Every smoothed channel and the kinematic closure are kept
//! here with their inputs, and a preparation given a [`Memo`] takes a
//! result from it only when its own inputs are the same bit for bit: a
//! reused result is exactly the one it would have computed. A moved IMU
//! zero then smooths that channel again and nothing else; a moved tyre
//! radius solves the closure again and smooths only what follows from it.

use std::sync::Arc;

use generated::racebike::Model;

use crate::smooth::{Smoothed, savitzky_golay};

/// Whether two channels are the same bit for bit.
fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// One smoothed channel and what it was smoothed from.
#[derive(Debug)]
pub struct Smoothing {
    input: Vec<f64>,
    dt: f64,
    half: usize,
    order: usize,
    /// The smoothed channel.
    pub out: Smoothed,
}

impl Smoothing {
    fn is_of(&self, x: &[f64], dt: f64, half: usize, order: usize) -> bool {
        self.dt.to_bits() == dt.to_bits()
            && self.half == half
            && self.order == order
            && same(&self.input, x)
    }
}

/// The kinematic closure of every sample (pitch and C1's height) and what
/// it was solved from.
#[derive(Debug)]
pub struct Closure {
    model: Model,
    /// Per sample: lean, swingarm angle, steer, fork stroke and the two
    /// tyre deflections, flattened.
    input: Vec<f64>,
    /// Pitch per sample, rad.
    pub pitch: Vec<f64>,
    /// C1's height per sample, m.
    pub z_c: Vec<f64>,
}

/// The intermediate results of one preparation.
#[derive(Debug, Default)]
pub struct Memo {
    smoothed: Vec<Arc<Smoothing>>,
    closure: Option<Arc<Closure>>,
}

/// A preparation's access to its own [`Memo`] (filled as it goes) and to a
/// neighbour's (read only).
pub struct Recall<'a> {
    /// What this preparation computed or took.
    pub own: Memo,
    reuse: Option<&'a Memo>,
}

impl<'a> Recall<'a> {
    /// Recording into a fresh memo, taking what matches from `reuse`.
    pub fn new(reuse: Option<&'a Memo>) -> Self {
        Self {
            own: Memo::default(),
            reuse,
        }
    }

    /// `x` smoothed as [`savitzky_golay`] does, or the neighbour's result
    /// for the same input.
    pub fn smoothed(&mut self, x: &[f64], dt: f64, half: usize, order: usize) -> Arc<Smoothing> {
        let found = self
            .reuse
            .and_then(|m| m.smoothed.iter().find(|s| s.is_of(x, dt, half, order)))
            .cloned();
        let s = found.unwrap_or_else(|| {
            Arc::new(Smoothing {
                input: x.to_vec(),
                dt,
                half,
                order,
                out: savitzky_golay(x, dt, half, order),
            })
        });
        self.own.smoothed.push(s.clone());
        s
    }

    /// The closure of every sample from `input` (six values a sample, see
    /// [`Closure`]) with `model`, solved by `solve` or the neighbour's for
    /// the same input and model. `solve` gives (pitch, z_c) per sample.
    pub fn closure<E>(
        &mut self,
        model: &Model,
        input: Vec<f64>,
        solve: impl FnOnce() -> Result<(Vec<f64>, Vec<f64>), E>,
    ) -> Result<Arc<Closure>, E> {
        let found = self
            .reuse
            .and_then(|m| m.closure.as_ref())
            .filter(|c| c.model == *model && same(&c.input, &input))
            .cloned();
        let c = match found {
            Some(c) => c,
            None => {
                let (pitch, z_c) = solve()?;
                Arc::new(Closure {
                    model: model.clone(),
                    input,
                    pitch,
                    z_c,
                })
            }
        };
        self.own.closure = Some(c.clone());
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_smoothing_is_reused_only_for_the_same_input_and_window() {
        let x: Vec<f64> = (0..200).map(|i| (i as f64 * 0.1).sin()).collect();
        let mut first = Recall::new(None);
        let a = first.smoothed(&x, 0.01, 12, 3);
        let memo = first.own;
        let mut second = Recall::new(Some(&memo));
        assert!(Arc::ptr_eq(&a, &second.smoothed(&x, 0.01, 12, 3)));
        // Any change of input, step, window or order computes afresh.
        let mut moved = x.clone();
        // The next float after one sample's value: the smallest change.
        moved[150] = f64::from_bits(moved[150].to_bits() + 1);
        for b in [
            second.smoothed(&moved, 0.01, 12, 3),
            second.smoothed(&x, 0.02, 12, 3),
            second.smoothed(&x, 0.01, 11, 3),
            second.smoothed(&x, 0.01, 12, 2),
        ] {
            assert!(!Arc::ptr_eq(&a, &b));
        }
        let fresh = second.smoothed(&moved, 0.01, 12, 3);
        assert_eq!(fresh.out, savitzky_golay(&moved, 0.01, 12, 3));
        assert_eq!(second.own.smoothed.len(), 6);
    }

    #[test]
    fn a_closure_is_reused_only_for_the_same_input_and_model() {
        let m = Model::default();
        let solved = || Ok::<_, ()>((vec![0.1], vec![0.4]));
        let mut first = Recall::new(None);
        let a = first.closure(&m, vec![0.0; 6], solved).unwrap();
        let memo = first.own;
        let mut second = Recall::new(Some(&memo));
        let again = second
            .closure(&m, vec![0.0; 6], || Err("solved again"))
            .unwrap();
        assert!(Arc::ptr_eq(&a, &again));
        assert_eq!(
            second
                .closure(&m, vec![0.0, 0.0, 0.0, 0.0, 0.0, 1e-3], || Err("solved"))
                .map(|_| ()),
            Err("solved")
        );
        let mut p = *m.params();
        p.r_cV += 1e-3;
        let moved = Model::new(p).unwrap();
        assert_eq!(
            second
                .closure(&moved, vec![0.0; 6], || Err("solved"))
                .map(|_| ()),
            Err("solved")
        );
    }
}
