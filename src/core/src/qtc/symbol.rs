//! One QTC symbol: `-`, `0` or `+`, and its base-3 digit.
//!
//! The digit order `-` = 0, `0` = 1, `+` = 2 makes the numeric order of state codes equal the
//! lexicographic order of state strings over `-` < `0` < `+`.

use std::fmt;

/// One qualitative symbol of a QTC state.
///
/// The derived order is `Minus < Zero < Plus`, the order used for state codes and listings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum Symbol {
    /// `-`: towards, to the left, slower, smaller angle.
    Minus = 0,
    /// `0`: none of the two, within the threshold.
    Zero = 1,
    /// `+`: away, to the right, faster, larger angle.
    Plus = 2,
}

impl Symbol {
    /// All symbols in code order.
    pub const ALL: [Symbol; 3] = [Symbol::Minus, Symbol::Zero, Symbol::Plus];

    /// The character printed for this symbol.
    pub const fn as_char(self) -> char {
        match self {
            Symbol::Minus => '-',
            Symbol::Zero => '0',
            Symbol::Plus => '+',
        }
    }

    /// The symbol printed as `c`, if any.
    pub const fn from_char(c: char) -> Option<Symbol> {
        match c {
            '-' => Some(Symbol::Minus),
            '0' => Some(Symbol::Zero),
            '+' => Some(Symbol::Plus),
            _ => None,
        }
    }

    /// Base-3 digit of the symbol (`-` = 0, `0` = 1, `+` = 2).
    pub const fn digit(self) -> u16 {
        self as u16
    }

    /// The symbol whose digit is `d`; `None` for `d > 2`.
    pub const fn from_digit(d: u16) -> Option<Symbol> {
        match d {
            0 => Some(Symbol::Minus),
            1 => Some(Symbol::Zero),
            2 => Some(Symbol::Plus),
            _ => None,
        }
    }

    /// The opposite symbol (`-` ↔ `+`, `0` stays): what swapping k and l does to q5 and q6.
    pub const fn negated(self) -> Symbol {
        match self {
            Symbol::Minus => Symbol::Plus,
            Symbol::Zero => Symbol::Zero,
            Symbol::Plus => Symbol::Minus,
        }
    }

    /// `true` for `0`.
    pub const fn is_zero(self) -> bool {
        matches!(self, Symbol::Zero)
    }
}

impl fmt::Display for Symbol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.as_char())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn char_round_trip_all_symbols() {
        for s in Symbol::ALL {
            assert_eq!(Symbol::from_char(s.as_char()), Some(s));
            assert_eq!(Symbol::from_digit(s.digit()), Some(s));
        }
        assert_eq!(Symbol::from_char('x'), None);
        assert_eq!(Symbol::from_digit(3), None);
    }

    #[test]
    fn order_matches_digit_order() {
        assert!(Symbol::Minus < Symbol::Zero && Symbol::Zero < Symbol::Plus);
    }

    #[test]
    fn negated_swaps_signs_only() {
        assert_eq!(Symbol::Minus.negated(), Symbol::Plus);
        assert_eq!(Symbol::Plus.negated(), Symbol::Minus);
        assert_eq!(Symbol::Zero.negated(), Symbol::Zero);
    }
}
