//! The words of a line-oriented scene file (NFF today), each with its line and
//! column, comments removed, and the typed reads a reader makes of them (numbers,
//! vectors, colours, counts), each with an error that says what was expected where.

use crate::scene::{Location, SceneError};
use glam::Vec3A;
use std::fmt;
use std::path::Path;

/// "`what` (`part`)", formatted only if an error needs it.
struct Part<D>(D, &'static str);

impl<D: fmt::Display> fmt::Display for Part<D> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{} ({})", self.0, self.1)
    }
}

/// One whitespace-separated word and where it starts.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Token<'a> {
    pub(crate) text: &'a str,
    pub(crate) at: Location,
}

/// The words of an NFF file, comments removed.
pub(crate) struct Tokens<'a> {
    pub(crate) words: Vec<Token<'a>>,
    pub(crate) next: usize,
    pub(crate) path: &'a Path,
    /// Where the file ends, for "the file ends inside …" errors.
    pub(crate) end: Location,
}

/// The words of `text`, and where it ends. Each line is cut at `comment`, when given.
pub(crate) fn split(text: &str, comment: Option<char>) -> (Vec<Token<'_>>, Location) {
    let mut words = Vec::new();
    let mut line_no = 0;
    for (i, line) in text.lines().enumerate() {
        line_no = i + 1;
        let line = match comment {
            Some(c) => line.split(c).next().unwrap_or(""),
            None => line,
        };
        // One pass over the line's characters, counting columns as it goes (a
        // one-line file of a million words stays linear).
        let mut start: Option<(usize, usize)> = None;
        for (column, (i, c)) in line.char_indices().enumerate() {
            match (c.is_whitespace(), start) {
                (false, None) => start = Some((i, column + 1)),
                (true, Some((from, col))) => {
                    words.push(Token {
                        text: &line[from..i],
                        at: Location {
                            line: line_no,
                            column: col,
                        },
                    });
                    start = None;
                }
                _ => {}
            }
        }
        if let Some((from, col)) = start {
            words.push(Token {
                text: &line[from..],
                at: Location {
                    line: line_no,
                    column: col,
                },
            });
        }
    }
    let end = Location {
        line: line_no.max(1),
        column: text.lines().last().map_or(1, |l| l.chars().count() + 1),
    };
    (words, end)
}

impl<'a> Tokens<'a> {
    pub(crate) fn error(&self, at: Location, message: impl Into<String>) -> SceneError {
        SceneError::Syntax {
            path: self.path.to_owned(),
            at,
            message: message.into(),
        }
    }

    /// A value that reads but makes no valid scene, at `at`.
    pub(crate) fn invalid(&self, at: Location, message: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            path: self.path.to_owned(),
            at,
            message: message.into(),
        }
    }

    pub(crate) fn peek(&self) -> Option<Token<'a>> {
        self.words.get(self.next).copied()
    }

    pub(crate) fn take(&mut self) -> Option<Token<'a>> {
        let t = self.peek();
        self.next += t.is_some() as usize;
        t
    }

    /// The next word as a finite number; `what` names it in the error, and is
    /// formatted only when there is one (a mesh's vertices are read by the million).
    pub(crate) fn number(&mut self, what: impl fmt::Display) -> Result<f64, SceneError> {
        match self.take() {
            None => Err(self.error(self.end, format!("the file ends where {what} was expected"))),
            Some(t) => match t.text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(self.error(t.at, format!("{what} must be finite, found `{}`", t.text))),
                Err(_) => Err(self.error(t.at, format!("expected {what}, found `{}`", t.text))),
            },
        }
    }

    /// The next word as a number that is finite in f32, the type geometry and
    /// colours are stored in.
    pub(crate) fn number_f32(&mut self, what: impl fmt::Display) -> Result<f32, SceneError> {
        let at = self.peek().map_or(self.end, |t| t.at);
        let v = self.number(&what)?;
        if v.abs() > f32::MAX as f64 {
            return Err(self.error(
                at,
                format!(
                    "{what} is {}, beyond the largest single-precision number (3.4e38)",
                    super::file::short(v)
                ),
            ));
        }
        Ok(v as f32)
    }

    pub(crate) fn vec3(&mut self, what: impl fmt::Display) -> Result<Vec3A, SceneError> {
        let x = self.number_f32(Part(&what, "x"))?;
        let y = self.number_f32(Part(&what, "y"))?;
        let z = self.number_f32(Part(&what, "z"))?;
        Ok(Vec3A::new(x, y, z))
    }

    pub(crate) fn rgb(&mut self, what: impl fmt::Display) -> Result<[f32; 3], SceneError> {
        let r = self.number_f32(Part(&what, "red"))?;
        let g = self.number_f32(Part(&what, "green"))?;
        let b = self.number_f32(Part(&what, "blue"))?;
        Ok([r, g, b])
    }

    /// A vertex count: a whole number of at least 3.
    pub(crate) fn count(&mut self, what: impl fmt::Display) -> Result<usize, SceneError> {
        let at = self.peek().map_or(self.end, |t| t.at);
        let n = self.number(&what)?;
        if n.fract() != 0.0 || !(3.0..=1e7).contains(&n) {
            return Err(self.error(
                at,
                format!("{what} must be a whole number from 3 to 10000000, found {n}"),
            ));
        }
        Ok(n as usize)
    }

    pub(crate) fn next_is_number(&self) -> bool {
        self.peek().is_some_and(|t| t.text.parse::<f64>().is_ok())
    }
}
