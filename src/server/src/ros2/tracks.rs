//! `TrackIds`: the history id of each ROS track. A track whose position jumps further than
//! `ros2.jump_distance_m` between two messages is taken as a new person (a reused id, a
//! tracker's swap) and gets a new history: its id gains a generation suffix (`<track>~<n>`),
//! so the histories never mix two people. (Tracks unseen longer than `stream.agent_timeout_s`
//! restart in the history table itself.)

use std::collections::HashMap;

#[derive(Debug, Clone, Copy)]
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

impl TrackIds {
    /// The history id of `track` at (`x`, `y`) at `stamp`, and whether it restarted.
    pub fn id(&mut self, track: &str, x: f64, y: f64, stamp: f64, jump: f64) -> (String, bool) {
        let (generation, restarted) = match self.tracks.get(track) {
            Some(last) if (x - last.x).hypot(y - last.y) > jump => (last.generation + 1, true),
            Some(last) => (last.generation, false),
            None => (0, false),
        };
        self.tracks.insert(
            track.to_string(),
            Last {
                generation,
                x,
                y,
                stamp,
            },
        );
        let id = if generation == 0 {
            track.to_string()
        } else {
            format!("{track}~{generation}")
        };
        (id, restarted)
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
        assert_eq!(ids.id("a", 0.0, 0.0, 1.0, 2.0), ("a".to_string(), false));
        assert_eq!(ids.id("a", 0.5, 0.0, 1.4, 2.0), ("a".to_string(), false));
        assert_eq!(ids.id("a", 9.0, 0.0, 1.8, 2.0), ("a~1".to_string(), true));
        assert_eq!(ids.id("a", 9.4, 0.0, 2.2, 2.0), ("a~1".to_string(), false));
        ids.forget_before(3.0);
        assert_eq!(ids.len(), 0);
        assert_eq!(ids.id("a", 0.0, 0.0, 4.0, 2.0), ("a".to_string(), false));
    }
}
