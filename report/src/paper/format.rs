//! How the report prints numbers and verdicts.

use super::{AGREE_WITHIN, DIGITS};

/// `x` to [`DIGITS`] significant digits, fixed notation between 1e-4 and 1e6.
pub(super) fn num(x: f64) -> String {
    num_digits(x, DIGITS)
}

pub(super) fn num_digits(x: f64, digits: usize) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return "n/a".into();
    }
    // Rust's formatting is correctly rounded and portable: take the exponent from it.
    let e = format!("{:.*e}", digits - 1, x);
    let exponent: i32 = e
        .split('e')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    if !(-4..6).contains(&exponent) {
        return e;
    }
    let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
    format!("{x:.decimals$}")
}

/// An input or a quoted value (a speed, a height, a duration, the paper's numbers): up to
/// [`DIGITS`] significant digits with trailing zeros dropped.
pub(super) fn val(x: f64) -> String {
    let s = num(x);
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A frequency, Hz, to 0.01 Hz below 100 Hz (bin frequencies print exactly enough).
pub(super) fn hz(f: f64) -> String {
    num_digits(f, if f < 10.0 { 3 } else { 4 })
}

/// Ratio ours/paper as "×1.23".
pub(super) fn ratio(ours: f64, paper: f64) -> String {
    format!("×{}", num_digits(ours / paper, 3))
}

/// "yes (×1.05)" within [`AGREE_WITHIN`], else "no (×3.1)".
pub(super) fn verdict(ours: f64, paper: f64) -> String {
    let r = ours / paper;
    let word = if (r - 1.0).abs() <= AGREE_WITHIN {
        "yes"
    } else {
        "no"
    };
    format!("{word} ({})", ratio(ours, paper))
}

/// Just the word of [`verdict`].
pub(super) fn agrees(ours: f64, paper: f64) -> bool {
    (ours / paper - 1.0).abs() <= AGREE_WITHIN
}

pub(super) fn row(quantity: &str, paper: &str, ours: &str, agree: &str, why: &str) -> [String; 5] {
    [quantity, paper, ours, agree, why].map(str::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_four_significant_digits_from_portable_formatting() {
        assert_eq!(num(0.29674), "0.2967");
        assert_eq!(num(1.43412), "1.434");
        assert_eq!(num(20.988), "20.99");
        assert_eq!(num(25300.0), "25300");
        assert_eq!(num(9.99996), "10.00");
        assert_eq!(num(4.07e-8), "4.070e-8");
        assert_eq!(num(-0.5), "-0.5000");
        assert_eq!(hz(1.5625), "1.56");
        assert_eq!(verdict(1.1, 1.0), "yes (×1.10)");
        assert_eq!(verdict(6.2, 1.0), "no (×6.20)");
    }
}
