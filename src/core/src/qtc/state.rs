//! A QTC state: 2 (QTC_B), 4 (QTC_C) or 6 (QTC_C2) symbols, printed without separators.
//!
//! States are small `Copy` values. Their base-3 code (most significant symbol first, `-` = 0,
//! `0` = 1, `+` = 2) orders them lexicographically over `-` < `0` < `+`.

use std::fmt;
use std::str::FromStr;

use super::error::{QtcError, Result};
use super::symbol::Symbol;

/// The largest number of symbols of a state (QTC_C2).
pub const MAX_SYMBOLS: usize = 6;

/// One QTC state: the symbols q1, q2[, q3, q4[, q5, q6]] in that order.
///
/// `Display` prints the symbols without separators (`-0+0`); `FromStr` parses that form back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct QtcState {
    /// Symbols; entries past `len` are `Zero` so that derived equality is exact.
    symbols: [Symbol; MAX_SYMBOLS],
    /// 2, 4 or 6.
    len: u8,
}

/// `true` for the lengths a state may have.
const fn valid_len(len: usize) -> bool {
    matches!(len, 2 | 4 | 6)
}

impl QtcState {
    /// Builds a state from its symbols; fails unless there are 2, 4 or 6.
    pub fn new(symbols: &[Symbol]) -> Result<Self> {
        if !valid_len(symbols.len()) {
            return Err(QtcError::InvalidLength {
                input: symbols.iter().map(|s| s.as_char()).collect(),
                len: symbols.len(),
            });
        }
        let mut out = [Symbol::Zero; MAX_SYMBOLS];
        out[..symbols.len()].copy_from_slice(symbols);
        Ok(QtcState {
            symbols: out,
            len: symbols.len() as u8,
        })
    }

    /// The all-`0` state of `n_symbols` symbols (the degenerate state); fails unless 2, 4 or 6.
    pub fn zero(n_symbols: usize) -> Result<Self> {
        if !valid_len(n_symbols) {
            return Err(QtcError::InvalidLength {
                input: "0".repeat(n_symbols.min(16)),
                len: n_symbols,
            });
        }
        Ok(QtcState {
            symbols: [Symbol::Zero; MAX_SYMBOLS],
            len: n_symbols as u8,
        })
    }

    /// Decodes a base-3 code (see the module header) into a state of `n_symbols` symbols.
    pub fn from_code(code: u16, n_symbols: usize) -> Option<Self> {
        if !valid_len(n_symbols) || u32::from(code) >= 3u32.pow(n_symbols as u32) {
            return None;
        }
        let mut symbols = [Symbol::Zero; MAX_SYMBOLS];
        let mut rest = code;
        for slot in symbols[..n_symbols].iter_mut().rev() {
            // `rest % 3` is always 0..=2, so the fallback is never taken.
            *slot = Symbol::from_digit(rest % 3).unwrap_or(Symbol::Zero);
            rest /= 3;
        }
        Some(QtcState {
            symbols,
            len: n_symbols as u8,
        })
    }

    /// Base-3 code of the state (`0 ..< 3^n_symbols`), most significant symbol first.
    pub fn code(&self) -> u16 {
        self.symbols()
            .iter()
            .fold(0u16, |acc, s| acc * 3 + s.digit())
    }

    /// The symbols q1.. in order.
    pub fn symbols(&self) -> &[Symbol] {
        &self.symbols[..usize::from(self.len)]
    }

    /// Symbol `i` (0-based: `symbol(0)` is q1), if the state has it.
    pub fn symbol(&self, i: usize) -> Option<Symbol> {
        self.symbols().get(i).copied()
    }

    /// Number of symbols: 2, 4 or 6.
    pub fn n_symbols(&self) -> usize {
        usize::from(self.len)
    }

    /// Number of `0` symbols (z in the CND count formula).
    pub fn n_zero(&self) -> usize {
        self.symbols().iter().filter(|s| s.is_zero()).count()
    }

    /// Number of non-`0` symbols (n in the CND count formula).
    pub fn n_nonzero(&self) -> usize {
        self.n_symbols() - self.n_zero()
    }

    /// `true` if every symbol is `0`.
    pub fn is_all_zero(&self) -> bool {
        self.n_zero() == self.n_symbols()
    }

    /// The state of the swapped pair (k ↔ l): q1 ↔ q2, q3 ↔ q4, q5 and q6 negated.
    pub fn swapped(&self) -> QtcState {
        let mut out = *self;
        out.symbols.swap(0, 1);
        out.symbols.swap(2, 3);
        out.symbols[4] = out.symbols[4].negated();
        out.symbols[5] = out.symbols[5].negated();
        out
    }

    /// The same state with symbol `i` replaced (no-op if `i` is past the end).
    pub fn with_symbol(mut self, i: usize, s: Symbol) -> QtcState {
        if i < self.n_symbols() {
            self.symbols[i] = s;
        }
        self
    }
}

impl fmt::Display for QtcState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for s in self.symbols() {
            write!(f, "{}", s.as_char())?;
        }
        Ok(())
    }
}

impl FromStr for QtcState {
    type Err = QtcError;

    /// Parses `-0+0`-style strings (no separators, no whitespace) of 2, 4 or 6 symbols.
    fn from_str(input: &str) -> Result<Self> {
        let mut symbols = [Symbol::Zero; MAX_SYMBOLS];
        let mut len = 0usize;
        for (position, c) in input.chars().enumerate() {
            let s = Symbol::from_char(c).ok_or_else(|| QtcError::InvalidSymbol {
                input: input.to_owned(),
                position,
                found: c,
            })?;
            if len < MAX_SYMBOLS {
                symbols[len] = s;
            }
            len += 1;
        }
        if !valid_len(len) {
            return Err(QtcError::InvalidLength {
                input: input.to_owned(),
                len,
            });
        }
        QtcState::new(&symbols[..len])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn print_parse_round_trip_all_lengths() -> Result<()> {
        for n in [2usize, 4, 6] {
            for code in 0..3u16.pow(n as u32) {
                let s = QtcState::from_code(code, n).ok_or(QtcError::InvalidLength {
                    input: String::new(),
                    len: n,
                })?;
                let text = s.to_string();
                assert_eq!(text.len(), n);
                assert_eq!(text.parse::<QtcState>()?, s);
                assert_eq!(s.code(), code);
            }
        }
        Ok(())
    }

    #[test]
    fn code_order_is_lexicographic() {
        assert_eq!("----".parse::<QtcState>().map(|s| s.code()), Ok(0));
        assert_eq!("---0".parse::<QtcState>().map(|s| s.code()), Ok(1));
        assert_eq!("0000".parse::<QtcState>().map(|s| s.code()), Ok(40));
        assert_eq!("++++".parse::<QtcState>().map(|s| s.code()), Ok(80));
        assert_eq!("00".parse::<QtcState>().map(|s| s.code()), Ok(4));
    }

    #[test]
    fn parse_rejects_bad_symbol() {
        let err = "-0x0".parse::<QtcState>();
        assert_eq!(
            err,
            Err(QtcError::InvalidSymbol {
                input: "-0x0".into(),
                position: 2,
                found: 'x'
            })
        );
        assert!("-,0,+,0".parse::<QtcState>().is_err());
        assert!(" -0+0".parse::<QtcState>().is_err());
        let msg = "-0x0"
            .parse::<QtcState>()
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(msg.contains("position 2"), "{msg}");
    }

    #[test]
    fn parse_rejects_bad_length() {
        for bad in ["", "-", "-0+", "-0+0-", "-0+0-0+", "--------"] {
            assert!(
                matches!(bad.parse::<QtcState>(), Err(QtcError::InvalidLength { .. })),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn swapped_exchanges_k_and_l() -> Result<()> {
        let s: QtcState = "-0+0".parse()?;
        assert_eq!(s.swapped().to_string(), "0-0+");
        let c2: QtcState = "-0+0-+".parse()?;
        assert_eq!(c2.swapped().to_string(), "0-0++-");
        assert_eq!(c2.swapped().swapped(), c2);
        let b: QtcState = "+-".parse()?;
        assert_eq!(b.swapped().to_string(), "-+");
        Ok(())
    }

    #[test]
    fn counts_and_zero_state() -> Result<()> {
        let s: QtcState = "-0+0".parse()?;
        assert_eq!((s.n_zero(), s.n_nonzero()), (2, 2));
        assert!(QtcState::zero(6)?.is_all_zero());
        assert_eq!(QtcState::zero(4)?.to_string(), "0000");
        assert!(QtcState::zero(3).is_err());
        assert!(QtcState::zero(8).is_err());
        assert_eq!(QtcState::from_code(81, 4), None);
        assert_eq!(QtcState::from_code(0, 5), None);
        Ok(())
    }
}
