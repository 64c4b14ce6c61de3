//! `Outcomes`: one counter per way a predict request can end (`ok` or an [`ErrorCode`]), the
//! shape shared by the since-start counters and the last-minute window.

use neurosym_proto::{ErrorCode, OutcomeCounts};

/// Number of outcomes: `ok` plus every error code.
pub const OUTCOMES: usize = 1 + ErrorCode::ALL.len();

/// The counter slot of an outcome: `None` is a forecast, else its error code.
pub fn outcome_index(code: Option<ErrorCode>) -> usize {
    match code {
        None => 0,
        Some(code) => 1 + ErrorCode::ALL.iter().position(|c| *c == code).unwrap_or(0),
    }
}

/// Counters laid out by [`outcome_index`], as the protocol's [`OutcomeCounts`].
pub fn outcome_counts(get: impl Fn(usize) -> u64) -> OutcomeCounts {
    let code = |c: ErrorCode| get(outcome_index(Some(c)));
    OutcomeCounts {
        ok: get(outcome_index(None)),
        bad_request: code(ErrorCode::BadRequest),
        unknown_model: code(ErrorCode::UnknownModel),
        overloaded: code(ErrorCode::Overloaded),
        internal: code(ErrorCode::Internal),
        unsupported_version: code(ErrorCode::UnsupportedVersion),
        payload_too_large: code(ErrorCode::PayloadTooLarge),
        shutting_down: code(ErrorCode::ShuttingDown),
        deadline_exceeded: code(ErrorCode::DeadlineExceeded),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_outcome_has_its_own_slot_and_field() {
        let mut seen = vec![outcome_index(None)];
        seen.extend(ErrorCode::ALL.iter().map(|c| outcome_index(Some(*c))));
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), OUTCOMES);
        // Slot i holds i + 1: every field of OutcomeCounts reads a different slot.
        let counts = outcome_counts(|i| i as u64 + 1);
        assert_eq!(counts.total(), (1..=OUTCOMES as u64).sum::<u64>());
        assert_eq!(counts.ok, 1);
        assert_eq!(
            counts.deadline_exceeded,
            outcome_index(Some(ErrorCode::DeadlineExceeded)) as u64 + 1
        );
    }
}
