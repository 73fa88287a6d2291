//! The location calculator: V+ location expressions as integrators type them.
//!
//! Grammar (whitespace is free, names are case-insensitive):
//!
//! ```text
//! location := term (":" term)*
//! term     := "trans" "(" num ("," num){0..5} ")"      omitted values are 0
//!           | ("rx" | "ry" | "rz") "(" num ")"          degrees
//!           | "inverse" "(" location ")"
//!           | "shift" "(" location "by" num "," num "," num ")"
//!           | "frame" "(" location "," location "," location "," location ")"
//!           | "joints" "(" num × 6 ")"                   flange by forward kinematics
//!           | "(" location ")"
//! num      := sum of products of signed numbers, with "(" ")"; e.g. 250+1.2, -90/2
//! ```
//!
//! Errors carry the 1-based column where the problem starts. Nesting is
//! limited to [`MAX_DEPTH`] levels (a hostile input cannot exhaust the stack)
//! and every number and result must be finite.

use std::fmt;

use super::kinematics::RobotModel;
use super::location::{FrameError, Location};

/// The deepest nesting of parentheses, calls and signs the parser follows;
/// far beyond any location an integrator types, far below the stack's limit.
pub const MAX_DEPTH: usize = 100;

/// A calculator error, with the 1-based column it points at.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExprError {
    /// The text does not follow the grammar.
    #[error("column {column}: {message}")]
    Syntax {
        /// 1-based column.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// `frame(..)` got degenerate points.
    #[error("column {column}: {source}")]
    Frame {
        /// 1-based column of the `frame` call.
        column: usize,
        /// The geometric problem.
        source: FrameError,
    },
}

impl ExprError {
    /// The 1-based column this error points at.
    #[must_use]
    pub fn column(&self) -> usize {
        match self {
            Self::Syntax { column, .. } | Self::Frame { column, .. } => *column,
        }
    }

    /// The expression with a caret under the column, then the message — for a terminal.
    #[must_use]
    pub fn render(&self, input: &str) -> String {
        let col = self.column().max(1);
        format!("{input}\n{}^\nerror: {self}", " ".repeat(col - 1))
    }
}

/// Evaluate a location expression; `joints(..)` uses `model`.
///
/// # Errors
/// A syntax error (with its column) or a degenerate `frame`.
pub fn eval(input: &str, model: &RobotModel) -> Result<Location, ExprError> {
    let mut p = Parser {
        chars: input.char_indices().collect(),
        pos: 0,
        model,
        depth: 0,
    };
    let loc = p.location()?;
    p.skip_ws();
    if p.pos < p.chars.len() {
        return Err(p.err(format!(
            "unexpected '{}' after a complete location (use ':' to compound)",
            p.chars[p.pos].1
        )));
    }
    if !loc.to_array().iter().all(|v| v.is_finite()) {
        return Err(ExprError::Syntax {
            column: 1,
            message: "the result is not a finite location (a number overflowed)".to_owned(),
        });
    }
    Ok(loc)
}

struct Parser<'a> {
    chars: Vec<(usize, char)>,
    pos: usize,
    model: &'a RobotModel,
    /// Current nesting depth (terms and factors being parsed).
    depth: usize,
}

impl fmt::Debug for Parser<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Parser at {}", self.pos)
    }
}

impl Parser<'_> {
    fn column(&self) -> usize {
        self.pos + 1
    }

    fn err(&self, message: impl Into<String>) -> ExprError {
        ExprError::Syntax {
            column: self.column(),
            message: message.into(),
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).map(|c| c.1)
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.pos += 1;
        }
    }

    fn eat(&mut self, c: char) -> bool {
        self.skip_ws();
        if self.peek() == Some(c) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: char, what: &str) -> Result<(), ExprError> {
        if self.eat(c) {
            Ok(())
        } else {
            let found = self
                .peek()
                .map_or_else(|| "the end".to_owned(), |f| format!("'{f}'"));
            Err(self.err(format!("expected '{c}' {what}, found {found}")))
        }
    }

    fn ident(&mut self) -> Option<(usize, String)> {
        self.skip_ws();
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_alphabetic()) {
            self.pos += 1;
        }
        if self.pos == start {
            None
        } else {
            let s: String = self.chars[start..self.pos].iter().map(|c| c.1).collect();
            Some((start + 1, s.to_ascii_lowercase()))
        }
    }

    fn location(&mut self) -> Result<Location, ExprError> {
        let mut acc = self.term()?;
        while self.eat(':') {
            acc = acc * self.term()?;
        }
        Ok(acc)
    }

    /// One level deeper, refused beyond [`MAX_DEPTH`].
    fn descend(&mut self) -> Result<(), ExprError> {
        if self.depth >= MAX_DEPTH {
            return Err(self.err(format!("nested more than {MAX_DEPTH} levels deep")));
        }
        self.depth += 1;
        Ok(())
    }

    fn term(&mut self) -> Result<Location, ExprError> {
        self.descend()?;
        let r = self.term_inner();
        self.depth -= 1;
        r
    }

    fn term_inner(&mut self) -> Result<Location, ExprError> {
        self.skip_ws();
        if self.eat('(') {
            let l = self.location()?;
            self.expect(')', "to close the parenthesis")?;
            return Ok(l);
        }
        let here = self.pos;
        let Some((col, name)) = self.ident() else {
            return Err(self.err(
                "expected a location: trans(..), rx(..), ry(..), rz(..), inverse(..), shift(..), frame(..), joints(..) or '('",
            ));
        };
        self.expect('(', &format!("after '{name}'"))?;
        let loc = match name.as_str() {
            "trans" => {
                let v = self.numbers(
                    1,
                    6,
                    "trans takes 1 to 6 numbers: x, y, z, yaw, pitch, roll",
                )?;
                let mut a = [0.0; 6];
                a[..v.len()].copy_from_slice(&v);
                Location::from_array(a)
            }
            "rx" | "ry" | "rz" => {
                let a = self.num()?;
                match name.as_str() {
                    "rx" => Location::rx(a),
                    "ry" => Location::ry(a),
                    _ => Location::rz(a),
                }
            }
            "inverse" => self.location()?.inverse(),
            "shift" => {
                let l = self.location()?;
                match self.ident() {
                    Some((_, by)) if by == "by" => {}
                    _ => return Err(self.err("expected 'by' in shift(L by dx, dy, dz)")),
                }
                let v = self.numbers(3, 3, "shift takes three offsets after 'by': dx, dy, dz")?;
                l.shift(v[0], v[1], v[2])
            }
            "frame" => {
                let l1 = self.location()?;
                self.expect(',', "between the locations of frame(L1, L2, L3, L4)")?;
                let l2 = self.location()?;
                self.expect(',', "between the locations of frame(L1, L2, L3, L4)")?;
                let l3 = self.location()?;
                self.expect(',', "between the locations of frame(L1, L2, L3, L4)")?;
                let l4 = self.location()?;
                Location::frame(&l1, &l2, &l3, &l4).map_err(|source| ExprError::Frame {
                    column: col,
                    source,
                })?
            }
            "joints" => {
                let v = self.numbers(6, 6, "joints takes six angles q1..q6 in degrees")?;
                let q: [f64; 6] = std::array::from_fn(|i| v[i]);
                self.model.forward(&q)
            }
            _ => {
                self.pos = here;
                self.skip_ws();
                return Err(self.err(format!(
                    "unknown function '{name}' (known: trans, rx, ry, rz, inverse, shift, frame, joints)"
                )));
            }
        };
        self.expect(')', &format!("to close {name}(..)"))?;
        Ok(loc)
    }

    /// Between `min` and `max` comma-separated numbers; stops before ')'.
    fn numbers(&mut self, min: usize, max: usize, usage: &str) -> Result<Vec<f64>, ExprError> {
        let mut v = vec![self.num()?];
        loop {
            self.skip_ws();
            if self.peek() == Some(',') {
                if v.len() == max {
                    return Err(self.err(format!("too many numbers: {usage}")));
                }
                self.pos += 1;
                v.push(self.num()?);
            } else {
                break;
            }
        }
        if v.len() < min {
            return Err(self.err(format!("too few numbers: {usage}")));
        }
        Ok(v)
    }

    fn num(&mut self) -> Result<f64, ExprError> {
        self.skip_ws();
        let col = self.column();
        let mut acc = self.product()?;
        loop {
            if self.eat('+') {
                acc += self.product()?;
            } else if self.eat('-') {
                acc -= self.product()?;
            } else if acc.is_finite() {
                return Ok(acc);
            } else {
                return Err(ExprError::Syntax {
                    column: col,
                    message: "the number overflows (not finite)".to_owned(),
                });
            }
        }
    }

    fn product(&mut self) -> Result<f64, ExprError> {
        let mut acc = self.factor()?;
        loop {
            if self.eat('*') {
                acc *= self.factor()?;
            } else if self.eat('/') {
                let col = self.column();
                let d = self.factor()?;
                if d == 0.0 {
                    return Err(ExprError::Syntax {
                        column: col,
                        message: "division by zero".to_owned(),
                    });
                }
                acc /= d;
            } else {
                return Ok(acc);
            }
        }
    }

    fn factor(&mut self) -> Result<f64, ExprError> {
        self.descend()?;
        let r = self.factor_inner();
        self.depth -= 1;
        r
    }

    fn factor_inner(&mut self) -> Result<f64, ExprError> {
        self.skip_ws();
        if self.eat('-') {
            return Ok(-self.factor()?);
        }
        if self.eat('+') {
            return self.factor();
        }
        if self.eat('(') {
            let v = self.num()?;
            self.expect(')', "to close the parenthesis")?;
            return Ok(v);
        }
        let start = self.pos;
        while self
            .peek()
            .is_some_and(|c| c.is_ascii_digit() || c == '.' || c == 'e' || c == 'E')
        {
            // An exponent may carry a sign: 1e-3.
            let c = self.chars[self.pos].1;
            self.pos += 1;
            if (c == 'e' || c == 'E') && matches!(self.peek(), Some('+' | '-')) {
                self.pos += 1;
            }
        }
        let text: String = self.chars[start..self.pos].iter().map(|c| c.1).collect();
        if text.is_empty() {
            let found = self
                .peek()
                .map_or_else(|| "the end".to_owned(), |f| format!("'{f}'"));
            return Err(self.err(format!("expected a number, found {found}")));
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(ExprError::Syntax {
                column: start + 1,
                message: format!("'{text}' is too large (not a finite number)"),
            }),
            Err(_) => Err(ExprError::Syntax {
                column: start + 1,
                message: format!("'{text}' is not a number"),
            }),
        }
    }
}
