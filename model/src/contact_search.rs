//! The switch search of [`crate::contact`]: a piece whose contact test fired is narrowed on
//! its dyadic grid, by exact pieces, to the one-unit piece that holds the switch.

use super::wheels::{switch_estimate, switch_inside, Wheels};
use super::{ContactMask, ContactSimulator, Substep};
use crate::state_space::State;

/// A switch search's bracket longer than `2^SEARCH_DIRECT` finest units is narrowed to
/// `1/2^SEARCH_SPLIT` of itself around the Hermite estimate in a round, a shorter one to one
/// unit: on `2^12` units (at most 4.1 µs) the cubic follows the exact signal to about
/// `(ω_max h)^4 / 384` of its amplitude, 1e-12 at ω_max = 1000 rad/s, so its crossing is
/// far inside a unit except at a grazing contact (then the search takes another round).
const SEARCH_SPLIT: u32 = 10;
/// See [`SEARCH_SPLIT`].
const SEARCH_DIRECT: u32 = 12;

impl ContactSimulator {
    /// Locates the first switch in the piece `bracket` = (start, length) in finest units of
    /// the sub-step `s`, whose test fired, from the state and wheels at its start `a` and its
    /// end `b` (both exact, under `mask`): the end of the one-unit piece that holds it, with
    /// the state and wheels there (or the bracket's end when no smaller piece's test fires:
    /// a suspected excursion that was none).
    ///
    /// Each round estimates the switch on the bracket's Hermite cubics (the exact values and
    /// rates at its ends, [`super::wheels::switch_estimate`]), then walks exact pieces (binary, the
    /// longest first) to the aligned sub-bracket of `1/2^`[`SEARCH_SPLIT`] of the bracket that
    /// holds the estimate (one unit once the bracket is at most `2^`[`SEARCH_DIRECT`] units)
    /// and over it, each piece tested as the walk tests it: the first whose test fires is the
    /// next bracket, else what is left after the sub-bracket. Every bracket is the exact
    /// solution's and shorter than the last, so the search ends on one unit, as a bisection
    /// does: the switch is within one unit ≤ [`super::SWITCH_TIME_TOLERANCE`] of the located time,
    /// and only where it lies within the tolerance depends on the estimates. A bracket of
    /// `2^19` units takes two rounds when they hold: about 11 exact pieces where a bisection
    /// takes 19 (11.9 measured over the 92 switches of the wheel-hop test of
    /// `model/tests/contact_switches.rs`, the rounds that missed included).
    #[inline(always)]
    pub(super) fn locate(
        &mut self,
        mask: ContactMask,
        s: &Substep,
        bracket: (u64, u64),
        a: (State, Wheels),
        b: (State, Wheels),
    ) -> (u64, State, Wheels) {
        let finest = self.dyadic.1;
        let unit = s.dt / (1u64 << finest) as f64;
        let (mut lo, mut n) = bracket;
        let ((mut x_lo, mut w_lo), (mut x_hi, mut w_hi)) = (a, b);
        'round: while n > 1 {
            let f = switch_estimate(mask, &w_lo, &w_hi, n as f64 * unit).unwrap_or(0.5);
            let width = if n <= 1 << SEARCH_DIRECT {
                1
            } else {
                1u64 << (63 - (n >> SEARCH_SPLIT).max(1).leading_zeros())
            };
            let offset = ((f * n as f64) as u64).min(n - 1) / width * width;
            let end = (offset + width).min(n);
            let (mut at, mut x_at, mut w_at) = (0u64, x_lo, w_lo);
            for span in [offset, end - offset] {
                let mut rest = span;
                while rest > 0 {
                    let len = 1u64 << (63 - rest.leading_zeros());
                    rest -= len;
                    let level = finest - len.trailing_zeros() as usize;
                    let (x_e, w_e) = self.piece(mask, &x_at, s, lo + at, level);
                    if switch_inside(mask, &w_at, &w_e, len as f64 * unit) {
                        (lo, n, x_lo, w_lo, x_hi, w_hi) = (lo + at, len, x_at, w_at, x_e, w_e);
                        continue 'round;
                    }
                    (at, x_at, w_at) = (at + len, x_e, w_e);
                }
            }
            if at == n {
                return (lo + n, x_at, w_at);
            }
            (lo, n, x_lo, w_lo) = (lo + at, n - at, x_at, w_at);
        }
        (lo + 1, x_hi, w_hi)
    }
}
