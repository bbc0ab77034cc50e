//! The command line's values, parsed with one style of message for every flag and every
//! subcommand (`--NAME VALUE: expected ...`, as the checks after parsing word theirs), and
//! clap's own errors put in the same words; every error exits with the same code.

use clap::builder::TypedValueParser;
use clap::error::{ContextKind, ContextValue, ErrorKind};
use std::ffi::OsStr;
use std::process::ExitCode;

/// The exit code of every error (`diff` exits 1 when the images differ, as `cmp` does).
pub const ERROR_EXIT: u8 = 2;

/// A value parser error that prints as `message` alone.
fn value_error(cmd: &clap::Command, message: String) -> clap::Error {
    let mut e = clap::Error::new(ErrorKind::ValueValidation).with_cmd(cmd);
    e.insert(ContextKind::Custom, ContextValue::String(message));
    e
}

/// `--NAME` of `arg`, or its value name for a positional argument.
fn flag(arg: Option<&clap::Arg>) -> String {
    match arg {
        Some(a) => match a.get_long() {
            Some(l) => format!("--{l}"),
            None => a.get_id().to_string(),
        },
        None => "value".into(),
    }
}

/// A whole number from `lo` to `hi`: `--aa 0: expected a whole number from 1 to 64`.
#[derive(Clone, Copy)]
pub struct Whole {
    lo: u64,
    hi: u64,
}

impl TypedValueParser for Whole {
    type Value = u64;
    fn parse_ref(&self, cmd: &clap::Command, arg: Option<&clap::Arg>, value: &OsStr) -> Result<u64, clap::Error> {
        let s = value.to_string_lossy();
        match s.trim().parse::<u64>() {
            Ok(v) if (self.lo..=self.hi).contains(&v) => Ok(v),
            _ => Err(value_error(
                cmd,
                format!("{} {s}: expected a whole number from {} to {}", flag(arg), self.lo, self.hi),
            )),
        }
    }
}

/// [`Whole`] as a `u32`.
pub fn whole_u32(lo: u32, hi: u32) -> impl TypedValueParser<Value = u32> {
    Whole { lo: lo as u64, hi: hi as u64 }.map(|v| v as u32)
}

/// [`Whole`] as a `u64`.
pub fn whole_u64(lo: u64, hi: u64) -> Whole {
    Whole { lo, hi }
}

/// [`Whole`] as a `usize`.
pub fn whole_usize(lo: usize, hi: usize) -> impl TypedValueParser<Value = usize> {
    Whole { lo: lo as u64, hi: hi as u64 }.map(|v| v as usize)
}

/// A number in `[lo, hi)` (`hi` infinite: no upper end, `inf` included), written as Rust parses floats
/// (`0.01`, `1e10`, `inf`); `what` describes the range in the message.
#[derive(Clone, Copy)]
pub struct Number {
    lo: f64,
    hi: f64,
    lo_open: bool,
    what: &'static str,
}

impl TypedValueParser for Number {
    type Value = f64;
    fn parse_ref(&self, cmd: &clap::Command, arg: Option<&clap::Arg>, value: &OsStr) -> Result<f64, clap::Error> {
        let s = value.to_string_lossy();
        match s.trim().parse::<f64>() {
            // `hi` infinite is no upper end: `inf` itself is in range.
            Ok(v)
                if !v.is_nan()
                    && (v > self.lo || (!self.lo_open && v == self.lo))
                    && (v < self.hi || v == f64::INFINITY && self.hi == f64::INFINITY) =>
            {
                Ok(v)
            }
            _ => Err(value_error(cmd, format!("{} {s}: expected {}", flag(arg), self.what))),
        }
    }
}

/// A positive number, no upper end (`inf` allowed): `what` says what it is.
pub fn positive(what: &'static str) -> Number {
    Number { lo: 0.0, hi: f64::INFINITY, lo_open: true, what }
}

/// A positive finite number.
pub fn positive_finite(what: &'static str) -> Number {
    Number { lo: 0.0, hi: f64::MAX, lo_open: true, what }
}

/// A number `lo <= v < hi`.
pub fn number_in(lo: f64, hi: f64, what: &'static str) -> impl TypedValueParser<Value = f32> {
    Number { lo, hi, lo_open: false, what }.map(|v| v as f32)
}

/// The message of a clap error in the style of the others: `--flag VALUE: expected ...`.
fn message(e: &clap::Error) -> String {
    let text = |k| match e.get(k) {
        Some(ContextValue::String(s)) => Some(s.clone()),
        Some(ContextValue::Strings(v)) => Some(v.join(", ")),
        _ => None,
    };
    match e.kind() {
        ErrorKind::ValueValidation if text(ContextKind::Custom).is_some() => {
            text(ContextKind::Custom).unwrap_or_default()
        }
        ErrorKind::InvalidValue => {
            let arg = text(ContextKind::InvalidArg).unwrap_or_default();
            let name = arg.split_whitespace().next().unwrap_or("value").to_string();
            let value = text(ContextKind::InvalidValue).unwrap_or_default();
            let valid: Vec<String> = match e.get(ContextKind::ValidValue) {
                Some(ContextValue::Strings(v)) => v.iter().map(|s| format!("`{s}`")).collect(),
                _ => Vec::new(),
            };
            match valid.split_last() {
                Some((last, rest)) if !rest.is_empty() => {
                    format!("{name} `{value}`: expected {} or {last}", rest.join(", "))
                }
                Some((last, _)) => format!("{name} `{value}`: expected {last}"),
                None => format!("{name}: a value is required"),
            }
        }
        ErrorKind::UnknownArgument => {
            let arg = text(ContextKind::InvalidArg).unwrap_or_default();
            let hint = match text(ContextKind::SuggestedArg) {
                Some(s) => format!("; did you mean `{}`?", s.trim_matches('\'')),
                None => String::new(),
            };
            format!("unexpected argument '{arg}'{hint} (`--help` lists the flags)")
        }
        _ => {
            // clap's own words for the rest (unknown flags with their suggestions, missing or
            // conflicting arguments), without its "error: " (added back below).
            let r = e.render().to_string();
            r.trim_start_matches("error: ").trim_end().to_string()
        }
    }
}

/// Prints a clap error (help and version to stdout, exit 0; errors to stderr in octoray's
/// style, exit [`ERROR_EXIT`]).
pub fn report(e: clap::Error) -> ExitCode {
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            ExitCode::SUCCESS
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            ExitCode::from(ERROR_EXIT)
        }
        _ => {
            eprintln!("error: {}", message(&e));
            ExitCode::from(ERROR_EXIT)
        }
    }
}
