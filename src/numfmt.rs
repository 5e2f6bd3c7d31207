//! Numbers in messages in engineering form: a fixed number of significant digits, in
//! plain notation from 1e-3 to 1e5 and in exponent notation outside it, so that a typo
//! such as dt = 1e300 s prints as `1.000e300`, not as 300 digits.

/// `x` with `sig` significant digits (at least 1): `0.1425`, `7.014e301`, `inf`.
pub fn eng(x: f64, sig: usize) -> String {
    let sig = sig.max(1);
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let magnitude = a.log10().floor() as i64;
        let decimals = (sig as i64 - 1 - magnitude).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.*e}", sig - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::eng;

    #[test]
    fn small_and_huge_numbers_stay_short() {
        assert_eq!(eng(0.14258, 3), "0.143");
        assert_eq!(eng(7.1, 2), "7.1");
        assert_eq!(eng(12345.6, 3), "12346");
        assert_eq!(eng(7.0137e301, 4), "7.014e301");
        assert_eq!(eng(-2.5e-7, 3), "-2.50e-7");
        assert_eq!(eng(0.0, 3), "0");
        assert_eq!(eng(f64::INFINITY, 3), "inf");
        assert!(eng(1e300, 4).len() < 12);
    }
}
