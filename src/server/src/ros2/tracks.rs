//! `TrackIds`: the history id of each ROS track. A track whose position jumps further than
//! `ros2.jump_distance_m` between two messages is taken as a new person (a reused id, a
//! tracker's swap) and gets a new history: its id gains a generation suffix (`<track>~<n>`),
//! so the histories never mix two people. (Tracks unseen longer than `stream.agent_timeout_s`
//! restart in the history table itself.)

use std::collections::HashMap;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Last {
    generation: u32,
    x: f64,
    y: f64,
    stamp: f64,
}

/// The generation of every recently seen track of one topic.
#[derive(Debug, Default)]
pub struct TrackIds {
    tracks: HashMap<String, Last>,
}

/// A track's history id for one message, not yet kept (see [`TrackIds::keep`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Seen {
    /// The history id: the track, or `<track>~<generation>` after a jump.
    pub id: String,
    /// Whether this message starts a new history for the track.
    pub restarted: bool,
    track: String,
    last: Last,
}

impl TrackIds {
    /// The history id of `track` at (`x`, `y`) at `stamp`: a new generation when it moved
    /// further than `jump`. Nothing changes until the message is accepted ([`TrackIds::keep`]).
    pub fn id(&self, track: &str, x: f64, y: f64, stamp: f64, jump: f64) -> Seen {
        let (generation, restarted) = match self.tracks.get(track) {
            Some(last) if (x - last.x).hypot(y - last.y) > jump => (last.generation + 1, true),
            Some(last) => (last.generation, false),
            None => (0, false),
        };
        let id = if generation == 0 {
            track.to_string()
        } else {
            format!("{track}~{generation}")
        };
        Seen {
            id,
            restarted,
            track: track.to_string(),
            last: Last {
                generation,
                x,
                y,
                stamp,
            },
        }
    }

    /// Keeps what an accepted message saw (a refused message leaves the tracks as they were).
    pub fn keep(&mut self, seen: impl IntoIterator<Item = Seen>) {
        for s in seen {
            self.tracks.insert(s.track, s.last);
        }
    }

    /// Forgets the tracks not seen since `oldest` (their histories are gone too).
    pub fn forget_before(&mut self, oldest: f64) {
        self.tracks.retain(|_, last| last.stamp >= oldest);
    }

    /// Tracks known now.
    pub fn len(&self) -> usize {
        self.tracks.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_jump_starts_a_new_history_and_a_step_does_not() {
        let mut ids = TrackIds::default();
        let mut see = |x: f64, stamp: f64| {
            let seen = ids.id("a", x, 0.0, stamp, 2.0);
            let out = (seen.id.clone(), seen.restarted);
            ids.keep([seen]);
            out
        };
        assert_eq!(see(0.0, 1.0), ("a".to_string(), false));
        assert_eq!(see(0.5, 1.4), ("a".to_string(), false));
        assert_eq!(see(9.0, 1.8), ("a~1".to_string(), true));
        assert_eq!(see(9.4, 2.2), ("a~1".to_string(), false));
        ids.forget_before(3.0);
        assert_eq!(ids.len(), 0);
        assert_eq!(ids.id("a", 0.0, 0.0, 4.0, 2.0).id, "a");
    }

    #[test]
    fn what_a_refused_message_saw_is_not_kept() {
        let mut ids = TrackIds::default();
        let first = ids.id("a", 0.0, 0.0, 1.0, 2.0);
        ids.keep([first]);
        // Seen 9 m away by a message that is then refused: not kept.
        assert!(ids.id("a", 9.0, 0.0, 1.4, 2.0).restarted);
        let next = ids.id("a", 0.4, 0.0, 1.8, 2.0);
        assert_eq!((next.id.as_str(), next.restarted), ("a", false));
    }
}
