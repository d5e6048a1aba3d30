//! Equal-style variable formulas: the arithmetic subset of LAMMPS's evaluator (numbers,
//! `+ - * / % ^`, comparisons, `&& || |^ !`, parentheses, math functions, constants, `v_name`).
//!
//! Precedence and associativity are LAMMPS's (checked against the 22 Jul 2025 binary): unary
//! `-` and `!` bind tighter than `^` (`-2^2` is 4), every binary operator is left-associative
//! (`2^3^2` is 64), then `^`, then `* / %`, `+ -`, `< <= > >=`, `== !=`, `&&`, `|| |^`.
//! `round` rounds halves up (`round(-2.5)` is -2), `%` is C `fmod`, dividing by 0 is an error.
//! Thermo keywords, per-atom values, compute/fix references and random numbers need a running
//! simulation and are refused.

/// How nested a formula (parentheses, unary operators, variable references) may be.
const MAX_DEPTH: usize = 200;

/// Resolves `v_name` references inside a formula.
pub(crate) trait Lookup {
    /// The numeric value of variable `name`; `depth` guards against reference cycles.
    fn value(&self, name: &str, depth: usize) -> Result<f64, String>;
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(&'static str),
    LParen,
    RParen,
    Comma,
}

fn tokenize(s: &str) -> Result<Vec<Tok>, String> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == b'.' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            let mut end_valid = i;
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                let digits_start = j;
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
                // LAMMPS takes a dangling exponent (`2e`) as part of the number.
                if j > digits_start {
                    end_valid = j;
                }
                i = j;
            }
            let text = &s[start..end_valid];
            let x: f64 = text
                .parse()
                .map_err(|_| format!("invalid number `{}`", &s[start..i]))?;
            out.push(Tok::Num(x));
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            if i < b.len() && b[i] == b'[' {
                return Err(format!(
                    "`{}[...]`: indexed references are not supported",
                    &s[start..i]
                ));
            }
            out.push(Tok::Ident(s[start..i].to_string()));
        } else {
            let two = if i + 1 < b.len() { &s[i..i + 2] } else { "" };
            let op: Option<&'static str> = match two {
                "<=" => Some("<="),
                ">=" => Some(">="),
                "==" => Some("=="),
                "!=" => Some("!="),
                "&&" => Some("&&"),
                "||" => Some("||"),
                "|^" => Some("|^"),
                _ => None,
            };
            if let Some(op) = op {
                out.push(Tok::Op(op));
                i += 2;
                continue;
            }
            let tok = match c {
                b'+' => Tok::Op("+"),
                b'-' => Tok::Op("-"),
                b'*' => Tok::Op("*"),
                b'/' => Tok::Op("/"),
                b'%' => Tok::Op("%"),
                b'^' => Tok::Op("^"),
                b'<' => Tok::Op("<"),
                b'>' => Tok::Op(">"),
                b'!' => Tok::Op("!"),
                b'(' => Tok::LParen,
                b')' => Tok::RParen,
                b',' => Tok::Comma,
                _ => {
                    let ch = s[i..].chars().next().unwrap_or('?');
                    return Err(format!("unexpected character `{ch}`"));
                }
            };
            out.push(tok);
            i += 1;
        }
    }
    Ok(out)
}

fn precedence(op: &str) -> Option<u8> {
    Some(match op {
        "||" | "|^" => 1,
        "&&" => 2,
        "==" | "!=" => 3,
        "<" | "<=" | ">" | ">=" => 4,
        "+" | "-" => 5,
        "*" | "/" | "%" => 6,
        "^" => 7,
        _ => return None,
    })
}

fn truth(x: bool) -> f64 {
    if x {
        1.0
    } else {
        0.0
    }
}

struct Parser<'a> {
    toks: Vec<Tok>,
    pos: usize,
    lookup: &'a dyn Lookup,
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos)
    }

    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).cloned();
        if t.is_some() {
            self.pos += 1;
        }
        t
    }

    fn enter(&mut self) -> Result<(), String> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err("formula nested too deeply".into());
        }
        Ok(())
    }

    fn expr(&mut self, min_prec: u8) -> Result<f64, String> {
        self.enter()?;
        let mut lhs = self.unary()?;
        while let Some(Tok::Op(op)) = self.peek() {
            let op: &'static str = op;
            let Some(prec) = precedence(op) else { break };
            if prec < min_prec {
                break;
            }
            self.pos += 1;
            let rhs = self.expr(prec + 1)?;
            lhs = binary(op, lhs, rhs)?;
        }
        self.depth -= 1;
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<f64, String> {
        self.enter()?;
        let v = match self.peek() {
            Some(Tok::Op("-")) => {
                self.pos += 1;
                -self.unary()?
            }
            Some(Tok::Op("!")) => {
                self.pos += 1;
                truth(self.unary()? == 0.0)
            }
            _ => self.primary()?,
        };
        self.depth -= 1;
        Ok(v)
    }

    fn primary(&mut self) -> Result<f64, String> {
        match self.next() {
            Some(Tok::Num(x)) => Ok(x),
            Some(Tok::LParen) => {
                let v = self.expr(0)?;
                match self.next() {
                    Some(Tok::RParen) => Ok(v),
                    _ => Err("missing `)`".into()),
                }
            }
            Some(Tok::Ident(name)) => {
                if self.peek() == Some(&Tok::LParen) {
                    self.pos += 1;
                    let mut args = Vec::new();
                    if self.peek() == Some(&Tok::RParen) {
                        self.pos += 1;
                    } else {
                        loop {
                            args.push(self.expr(0)?);
                            match self.next() {
                                Some(Tok::Comma) => continue,
                                Some(Tok::RParen) => break,
                                _ => {
                                    return Err(format!(
                                        "missing `)` after the arguments of {name}()"
                                    ))
                                }
                            }
                        }
                    }
                    function(&name, &args)
                } else {
                    self.identifier(&name)
                }
            }
            Some(Tok::Op(op)) => Err(format!("unexpected operator `{op}`")),
            Some(Tok::RParen) => Err("unexpected `)`".into()),
            Some(Tok::Comma) => Err("unexpected `,`".into()),
            None => Err("unexpected end of formula".into()),
        }
    }

    fn identifier(&mut self, name: &str) -> Result<f64, String> {
        if let Some(var) = name.strip_prefix("v_") {
            return self.lookup.value(var, self.depth);
        }
        match name {
            "PI" => Ok(std::f64::consts::PI),
            "version" => Ok(20250722.0),
            "on" | "true" | "yes" => Ok(1.0),
            "off" | "false" | "no" => Ok(0.0),
            _ if name.starts_with("c_") || name.starts_with("f_") => Err(format!(
                "`{name}`: compute and fix references need a running simulation (not supported)"
            )),
            _ => Err(format!(
                "`{name}`: thermo keywords and atom values need a running simulation (not supported)"
            )),
        }
    }
}

fn binary(op: &str, a: f64, b: f64) -> Result<f64, String> {
    Ok(match op {
        "+" => a + b,
        "-" => a - b,
        "*" => a * b,
        "/" => {
            if b == 0.0 {
                return Err("divide by 0".into());
            }
            a / b
        }
        "%" => {
            if b == 0.0 {
                return Err("modulo 0".into());
            }
            a % b
        }
        "^" => a.powf(b),
        "<" => truth(a < b),
        "<=" => truth(a <= b),
        ">" => truth(a > b),
        ">=" => truth(a >= b),
        "==" => truth(a == b),
        "!=" => truth(a != b),
        "&&" => truth(a != 0.0 && b != 0.0),
        "||" => truth(a != 0.0 || b != 0.0),
        "|^" => truth((a != 0.0) != (b != 0.0)),
        _ => return Err(format!("unknown operator `{op}`")),
    })
}

fn function(name: &str, args: &[f64]) -> Result<f64, String> {
    let want = match name {
        "atan2" => 2,
        "ternary" => 3,
        "sqrt" | "exp" | "ln" | "log" | "abs" | "sin" | "cos" | "tan" | "asin" | "acos"
        | "atan" | "ceil" | "floor" | "round" | "sign" => 1,
        _ => {
            return Err(format!(
                "{name}(): not a supported math function (sqrt exp ln log abs sin cos tan asin acos atan atan2 ceil floor round sign ternary)"
            ))
        }
    };
    if args.len() != want {
        return Err(format!(
            "{name}() takes {want} argument(s), got {}",
            args.len()
        ));
    }
    let x = args[0];
    Ok(match name {
        "sqrt" => {
            if x < 0.0 {
                return Err("sqrt of a negative value".into());
            }
            x.sqrt()
        }
        "exp" => x.exp(),
        "ln" | "log" => {
            if x <= 0.0 {
                return Err(format!("{name} of a zero or negative value"));
            }
            if name == "ln" {
                x.ln()
            } else {
                x.log10()
            }
        }
        "abs" => x.abs(),
        "sin" => x.sin(),
        "cos" => x.cos(),
        "tan" => x.tan(),
        "asin" | "acos" => {
            if !(-1.0..=1.0).contains(&x) {
                return Err(format!("{name} of a value outside [-1, 1]"));
            }
            if name == "asin" {
                x.asin()
            } else {
                x.acos()
            }
        }
        "atan" => x.atan(),
        "atan2" => x.atan2(args[1]),
        "ceil" => x.ceil(),
        "floor" => x.floor(),
        "round" => (x + 0.5).floor(),
        "sign" => {
            if x >= 0.0 {
                1.0
            } else {
                -1.0
            }
        }
        "ternary" => {
            if x != 0.0 {
                args[1]
            } else {
                args[2]
            }
        }
        _ => unreachable!("checked above"),
    })
}

/// Evaluates `formula`; `depth` is the reference depth of the variable being evaluated.
pub(crate) fn evaluate(formula: &str, lookup: &dyn Lookup, depth: usize) -> Result<f64, String> {
    if depth > MAX_DEPTH {
        return Err("variables reference each other too deeply (a cycle?)".into());
    }
    let toks = tokenize(formula)?;
    if toks.is_empty() {
        return Err("empty formula".into());
    }
    let mut p = Parser {
        toks,
        pos: 0,
        lookup,
        depth,
    };
    let v = p.expr(0)?;
    match p.peek() {
        None => Ok(v),
        Some(Tok::RParen) => Err("unbalanced `)`".into()),
        Some(t) => Err(format!("unexpected {t:?} after a complete value")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Vars;
    impl Lookup for Vars {
        fn value(&self, name: &str, depth: usize) -> Result<f64, String> {
            match name {
                "a" => Ok(5.0),
                "loop" => evaluate("v_loop + 1", self, depth + 1),
                _ => Err(format!("no variable {name}")),
            }
        }
    }

    fn ev(s: &str) -> Result<f64, String> {
        evaluate(s, &Vars, 0)
    }

    #[test]
    fn matches_lammps_precedence() {
        // Values printed by the LAMMPS 22 Jul 2025 binary for the same formulas.
        let cases: &[(&str, f64)] = &[
            ("-2^2", 4.0),
            ("2^3^2", 64.0),
            ("7%3", 1.0),
            ("1+2*3", 7.0),
            ("10/4", 2.5),
            ("-3%2", -1.0),
            ("2*-3", -6.0),
            ("2^-1", 0.5),
            ("!0", 1.0),
            ("!2", 0.0),
            ("1<2", 1.0),
            ("2==2.0", 1.0),
            ("1&&0", 0.0),
            ("0||3", 1.0),
            ("3 |^ 1", 0.0),
            ("2<3<4", 1.0),
            ("3>2>1", 0.0),
            ("1 == 1 && 2 < 1 || 1", 1.0),
            ("2--1", 3.0),
            ("3-2-1", 0.0),
            ("2/2/2", 0.5),
            ("4/2*2", 4.0),
            ("-v_a", -5.0),
            ("v_a*3+1", 16.0),
            ("- 3", -3.0),
            ("-!0", -1.0),
            ("!!3", 1.0),
            ("round(-2.5)", -2.0),
            ("round(2.5)", 3.0),
            ("floor(2.7)+ceil(-2.7)", 0.0),
            ("ternary(0,1,2)", 2.0),
            ("sign(-3)", -1.0),
            ("1==1==1", 1.0),
            ("7%-3", 1.0),
            ("-7%3", -1.0),
            ("0^0", 1.0),
            ("2e", 2.0),
            (".5", 0.5),
            ("5.", 5.0),
            ("1.5E2", 150.0),
            ("yes+on", 2.0),
            ("version", 20250722.0),
            ("2*(3+4)", 14.0),
            ("log(100)", 2.0),
        ];
        for &(f, want) in cases {
            assert_eq!(ev(f), Ok(want), "{f}");
        }
        assert_eq!(ev("PI*2"), Ok(std::f64::consts::TAU));
        assert_eq!(ev("abs(-2)*atan2(1,0)"), Ok(std::f64::consts::PI));
        assert!(ev("-2^0.5").unwrap().is_nan());
        assert_eq!(ev("10^400"), Ok(f64::INFINITY));
    }

    #[test]
    fn refuses_what_lammps_refuses() {
        for bad in [
            "+3",
            "1/0.0",
            "5%0",
            "sqrt(-1)",
            "ln(0)",
            "log(-1)",
            "asin(2)",
            "(1",
            "1)",
            "",
            "1e3e",
            "v_undefined",
            "step",
            "c_1",
            "x[3]",
            "random(1,2,3)",
            "atan2(1)",
            "1 2",
            "2 ^",
            "#",
            "v_loop",
        ] {
            assert!(ev(bad).is_err(), "{bad}");
        }
        let deep = format!("{}1{}", "(".repeat(1000), ")".repeat(1000));
        assert!(ev(&deep).unwrap_err().contains("deeply"));
        let unary = format!("{}1", "-".repeat(1000));
        assert!(ev(&unary).is_err());
    }
}
