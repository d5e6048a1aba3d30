//! Numbers as LAMMPS reads and prints them: the strict float and integer syntax of its parsers
//! and C `printf` `%g`, `%e` and `%f`.

/// True when `s` has the form LAMMPS accepts for a floating-point value:
/// `[+-]` then digits with an optional `.` (or `.` then digits), then an optional exponent
/// `e`/`E` `[+-]` digits. `nan`, `inf`, hexadecimal and empty strings are not numbers.
pub(crate) fn is_float_syntax(s: &str) -> bool {
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let int_start = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    let int_digits = i - int_start;
    let mut frac_digits = 0;
    if i < b.len() && b[i] == b'.' {
        i += 1;
        let frac_start = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        frac_digits = i - frac_start;
    }
    if int_digits + frac_digits == 0 {
        return false;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
            i += 1;
        }
        let exp_start = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i == exp_start {
            return false;
        }
    }
    i == b.len()
}

/// A finite float in LAMMPS syntax (correctly rounded, as C `strtod`), or `None`.
pub(crate) fn parse_float(s: &str) -> Option<f64> {
    if !is_float_syntax(s) {
        return None;
    }
    s.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// An integer in LAMMPS syntax (`[+-]digits`) that fits an `i64`, or `None`.
pub(crate) fn parse_int(s: &str) -> Option<i64> {
    let digits = s.strip_prefix(['+', '-']).unwrap_or(s);
    if digits.is_empty() || !digits.bytes().all(|c| c.is_ascii_digit()) {
        return None;
    }
    s.parse::<i64>().ok()
}

/// A count written as bare digits (no sign), as the data-file header takes it.
pub(crate) fn parse_count(s: &str) -> Option<u64> {
    if s.is_empty() || !s.bytes().all(|c| c.is_ascii_digit()) {
        return None;
    }
    s.parse::<u64>().ok()
}

/// `inf`, `-inf`, `nan` or `-nan` as glibc prints a non-finite value.
fn non_finite(x: f64, upper: bool) -> String {
    let s = if x.is_nan() {
        if x.is_sign_negative() {
            "-nan"
        } else {
            "nan"
        }
    } else if x > 0.0 {
        "inf"
    } else {
        "-inf"
    };
    if upper {
        s.to_uppercase()
    } else {
        s.to_string()
    }
}

/// Splits Rust's `{:.Ne}` output into the mantissa and the decimal exponent.
fn sci_parts(x: f64, digits_after_point: usize) -> (String, i32) {
    let s = format!("{:.*e}", digits_after_point, x);
    match s.split_once('e') {
        Some((m, e)) => (m.to_string(), e.parse().unwrap_or(0)),
        None => (s, 0),
    }
}

/// C `printf("%.*e", prec, x)` (`%E` when `upper`): exact decimal rounding, exponent with a
/// sign and at least two digits.
pub(crate) fn format_e(x: f64, prec: usize, upper: bool) -> String {
    if !x.is_finite() {
        return non_finite(x, upper);
    }
    let (m, e) = sci_parts(x, prec);
    let sign = if e < 0 { '-' } else { '+' };
    let e_char = if upper { 'E' } else { 'e' };
    format!("{m}{e_char}{sign}{:02}", e.unsigned_abs())
}

/// C `printf("%.*f", prec, x)`.
pub(crate) fn format_f(x: f64, prec: usize, upper: bool) -> String {
    if !x.is_finite() {
        return non_finite(x, upper);
    }
    format!("{:.*}", prec, x)
}

/// Removes trailing zeros after a decimal point, and the point if nothing follows it.
fn trim_fraction(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// C `printf("%.*g", prec, x)` (`%G` when `upper`): `prec` significant digits (0 means 1),
/// scientific notation when the exponent is below -4 or at least `prec`, trailing zeros
/// removed. LAMMPS prints equal-style variables with `%.15g` and immediate `$()` values with
/// `%.20g`.
pub(crate) fn format_g(x: f64, prec: usize, upper: bool) -> String {
    if !x.is_finite() {
        return non_finite(x, upper);
    }
    let p = prec.max(1);
    if x == 0.0 {
        return if x.is_sign_negative() { "-0" } else { "0" }.to_string();
    }
    // The exponent after rounding to p significant digits decides the notation.
    let (m, e) = sci_parts(x, p - 1);
    if e < -4 || i64::from(e) >= p as i64 {
        let sign = if e < 0 { '-' } else { '+' };
        let e_char = if upper { 'E' } else { 'e' };
        format!("{}{e_char}{sign}{:02}", trim_fraction(&m), e.unsigned_abs())
    } else {
        let decimals = (p as i64 - 1 - i64::from(e)).max(0) as usize;
        trim_fraction(&format!("{:.*}", decimals, x)).to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_syntax_is_strict() {
        for ok in [
            "1", "-1", "+1", "1.", ".5", "-.5", "1.5e3", "1E-3", "+1.5E+0", "0", "007", "1e0",
        ] {
            assert!(is_float_syntax(ok), "{ok}");
        }
        for bad in [
            "", "-", ".", "e5", "1e", "1e+", "nan", "NaN", "inf", "-inf", "infinity", "0x10",
            "1.5f", "1,5", "1..2", "1e5.5", " 1", "1 ", "#", "1d0", "--1", "+-1",
        ] {
            assert!(!is_float_syntax(bad), "{bad}");
        }
        assert_eq!(parse_float("1e400"), None);
        assert_eq!(
            parse_float("-0.0").map(f64::to_bits),
            Some((-0.0f64).to_bits())
        );
        assert_eq!(parse_float("0.1"), Some(0.1));
    }

    #[test]
    fn integers() {
        assert_eq!(parse_int("12"), Some(12));
        assert_eq!(parse_int("-12"), Some(-12));
        assert_eq!(parse_int("+3"), Some(3));
        for bad in [
            "",
            "1.0",
            "1e3",
            "-",
            "+",
            "0x1",
            "99999999999999999999",
            "1 ",
        ] {
            assert_eq!(parse_int(bad), None, "{bad}");
        }
        assert_eq!(parse_count("5"), Some(5));
        assert_eq!(parse_count("-5"), None);
        assert_eq!(parse_count("+5"), None);
    }

    #[test]
    fn printf_g_matches_glibc() {
        // Expected strings: glibc printf, checked against what LAMMPS prints.
        let cases: &[(f64, usize, &str)] = &[
            (1.0 / 3.0, 15, "0.333333333333333"),
            (1.0 / 3.0, 20, "0.33333333333333331483"),
            (7.0, 15, "7"),
            (100.0, 15, "100"),
            (0.1, 15, "0.1"),
            (0.1 + 0.2, 20, "0.30000000000000004441"),
            (0.1 + 0.2, 15, "0.3"),
            (1e20, 20, "1e+20"),
            (1e15, 15, "1e+15"),
            (1e14, 15, "100000000000000"),
            (123456789012345678.0, 20, "123456789012345680"),
            (0.0001, 15, "0.0001"),
            (0.00001, 15, "1e-05"),
            (1.5e-7, 15, "1.5e-07"),
            (-2.5, 15, "-2.5"),
            (0.0, 15, "0"),
            (-0.0, 15, "-0"),
            (std::f64::consts::PI, 20, "3.141592653589793116"),
            (2f64.sqrt(), 20, "1.4142135623730951455"),
            (0.003, 20, "0.0030000000000000000625"),
            (999999999999999.9, 15, "1e+15"),
            (1e300, 15, "1e+300"),
            (f64::NAN, 15, "nan"),
            (-f64::NAN, 15, "-nan"),
            (f64::INFINITY, 15, "inf"),
        ];
        for &(x, p, want) in cases {
            assert_eq!(format_g(x, p, false), want, "{x:e} %.{p}g");
        }
        assert_eq!(format_g(1e-5, 3, true), "1E-05");
    }

    #[test]
    fn printf_e_and_f() {
        assert_eq!(format_e(1234.56, 3, false), "1.235e+03");
        assert_eq!(format_e(0.000123, 2, true), "1.23E-04");
        assert_eq!(format_e(1e100, 1, false), "1.0e+100");
        assert_eq!(format_f(1.0 / 3.0, 3, false), "0.333");
        assert_eq!(format_f(2.0, 0, false), "2");
        assert_eq!(format_f(-1e-9, 2, false), "-0.00");
    }
}
