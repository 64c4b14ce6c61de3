//! `StreamTable`: the bounded history of every stream and agent, fed one frame at a time.
//!
//! Per stream: its coordinate frame, the last stamp, and per agent the raw observed points of the
//! last `history_s` seconds (at most `max_points_per_agent`). Points are stored as observed;
//! resampling to the model's step happens when a forecast is built, by the same `prepare` as a
//! predict query, so a stream's forecast equals the predict answer to the snapshot of the same
//! points. A frame is checked completely before it changes anything: a refused frame leaves the
//! stream as it was.

use std::collections::{HashMap, HashSet, VecDeque};
use std::time::Instant;

use neurosym_proto::{AgentKind, AgentTrack, Observation, Snapshot, StampedPoint, keys};

use crate::config::Limits;
use crate::prepare::validate;
use crate::stream::error::StreamError;
use crate::stream_config::StreamConfig;

/// Estimated bytes of a stream's own state beside its agents (and its name).
const STREAM_BYTES: usize = 256;
/// Estimated bytes of an agent's state beside its points (and its id).
const AGENT_BYTES: usize = 128;
/// Bytes of one stored point.
const POINT_BYTES: usize = std::mem::size_of::<StampedPoint>();

/// A forecast that a frame made due: the snapshot of the stream's window and the model asked.
#[derive(Debug, Clone, PartialEq)]
pub struct Due {
    /// Every agent of the frame with its kept history, in frame order; `request_id` is
    /// `<stream>/<seq>`.
    pub snapshot: Snapshot,
    /// The model the frame asked for (`default` when it named none).
    pub model: String,
}

/// What one accepted frame did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ingested {
    /// The forecast it made due, if any (per frame, or per `forecast_interval_s`).
    pub due: Option<Due>,
    /// Agents of the stream dropped because they were unseen too long.
    pub expired_agents: usize,
}

#[derive(Debug)]
struct Track {
    kind: AgentKind,
    points: VecDeque<StampedPoint>,
    last_seen: f64,
}

impl Track {
    fn bytes(id: &str, points: usize) -> usize {
        AGENT_BYTES + id.len() + points * POINT_BYTES
    }
}

#[derive(Debug)]
struct Stream {
    frame_id: String,
    last_stamp: f64,
    last_frame: Instant,
    last_forecast: Option<f64>,
    agents: HashMap<String, Track>,
    bytes: usize,
}

/// Every stream's history. See the module docs.
#[derive(Debug)]
pub struct StreamTable {
    cfg: StreamConfig,
    limits: Limits,
    streams: HashMap<String, Stream>,
    memory: usize,
}

/// The frame as a snapshot of one point per agent, for predict's validation.
fn as_snapshot(name: &str, frame: &Observation) -> Snapshot {
    let agents = frame
        .agents
        .iter()
        .map(|a| AgentTrack {
            id: a.id.clone(),
            kind: a.kind,
            history: vec![StampedPoint {
                t: frame.stamp,
                x: a.x,
                y: a.y,
            }],
        })
        .collect();
    Snapshot {
        version: frame.version,
        request_id: format!("{name}/{}", frame.seq),
        stamp: frame.stamp,
        frame_id: frame.frame_id.clone(),
        agents,
        static_objects: frame.static_objects.clone(),
        options: frame.options.clone(),
    }
}

impl StreamTable {
    /// An empty table under `cfg`, checking frames against the predict `limits`.
    pub fn new(cfg: StreamConfig, limits: Limits) -> Self {
        Self {
            cfg,
            limits,
            streams: HashMap::new(),
            memory: 0,
        }
    }

    /// Streams tracked now.
    pub fn streams(&self) -> usize {
        self.streams.len()
    }

    /// Agents tracked now, over all streams.
    pub fn agents(&self) -> usize {
        self.streams.values().map(|s| s.agents.len()).sum()
    }

    /// Estimated bytes held now.
    pub fn memory(&self) -> usize {
        self.memory
    }

    /// Adds `frame` to stream `name`'s history, or refuses it (leaving the stream unchanged).
    pub fn ingest(
        &mut self,
        name: &str,
        frame: &Observation,
        now: Instant,
    ) -> Result<Ingested, StreamError> {
        let snapshot = as_snapshot(name, frame);
        validate(&snapshot, &self.limits)?;
        let model = frame.model.as_deref().unwrap_or(keys::DEFAULT_MODEL);
        if !keys::valid_model_name(model) {
            return Err(StreamError::BadModelName(model.to_string()));
        }
        self.check(name, frame)?;
        let history_s = self.cfg.history_s;
        let max_points = self.cfg.max_points_per_agent;
        let timeout = self.cfg.agent_timeout_s;
        let stream = self
            .streams
            .entry(name.to_string())
            .or_insert_with(|| Stream {
                frame_id: frame.frame_id.clone(),
                last_stamp: f64::NEG_INFINITY,
                last_frame: now,
                last_forecast: None,
                agents: HashMap::new(),
                bytes: 0,
            });
        stream.last_stamp = frame.stamp;
        stream.last_frame = now;
        for agent in &frame.agents {
            let track = stream
                .agents
                .entry(agent.id.clone())
                .or_insert_with(|| Track {
                    kind: agent.kind,
                    points: VecDeque::new(),
                    last_seen: frame.stamp,
                });
            if frame.stamp - track.last_seen > timeout {
                // Back after its timeout, before a frame without it dropped it: a new history.
                track.points.clear();
            }
            track.kind = agent.kind;
            track.last_seen = frame.stamp;
            track.points.push_back(StampedPoint {
                t: frame.stamp,
                x: agent.x,
                y: agent.y,
            });
        }
        let before = stream.agents.len();
        stream
            .agents
            .retain(|_, track| frame.stamp - track.last_seen <= timeout);
        let expired_agents = before - stream.agents.len();
        let oldest = frame.stamp - history_s;
        for track in stream.agents.values_mut() {
            while track.points.len() > max_points
                || track.points.front().is_some_and(|p| p.t < oldest)
            {
                track.points.pop_front();
            }
        }
        let bytes = STREAM_BYTES
            + name.len()
            + stream
                .agents
                .iter()
                .map(|(id, t)| Track::bytes(id, t.points.len()))
                .sum::<usize>();
        self.memory = self.memory - stream.bytes + bytes;
        stream.bytes = bytes;
        let interval = self.cfg.forecast_interval_s;
        let due = stream
            .last_forecast
            .is_none_or(|last| frame.stamp - last >= interval - 1e-9);
        let due = due.then(|| {
            stream.last_forecast = Some(frame.stamp);
            let mut snapshot = snapshot;
            for agent in &mut snapshot.agents {
                if let Some(track) = stream.agents.get(&agent.id) {
                    agent.history = track.points.iter().copied().collect();
                }
            }
            Due {
                snapshot,
                model: model.to_string(),
            }
        });
        Ok(Ingested {
            due,
            expired_agents,
        })
    }

    /// The stream rules and limits `frame` must pass before it changes anything.
    fn check(&self, name: &str, frame: &Observation) -> Result<(), StreamError> {
        let timeout = self.cfg.agent_timeout_s;
        let (kept, new_bytes) = match self.streams.get(name) {
            Some(stream) => {
                if frame.stamp <= stream.last_stamp {
                    return Err(StreamError::OutOfOrder {
                        stamp: frame.stamp,
                        last: stream.last_stamp,
                    });
                }
                if frame.frame_id != stream.frame_id {
                    return Err(StreamError::FrameChanged {
                        was: stream.frame_id.clone(),
                        now: frame.frame_id.clone(),
                    });
                }
                let kept: HashSet<&str> = stream
                    .agents
                    .iter()
                    .filter(|(_, t)| frame.stamp - t.last_seen <= timeout)
                    .map(|(id, _)| id.as_str())
                    .collect();
                (kept, 0)
            }
            None => {
                if self.streams.len() >= self.cfg.max_streams {
                    return Err(StreamError::TooManyStreams {
                        max: self.cfg.max_streams,
                    });
                }
                (HashSet::new(), STREAM_BYTES + name.len())
            }
        };
        let new: Vec<&str> = frame
            .agents
            .iter()
            .map(|a| a.id.as_str())
            .filter(|id| !kept.contains(id))
            .collect();
        let count = kept.len() + new.len();
        if count > self.cfg.max_agents {
            return Err(StreamError::TooManyAgents {
                count,
                max: self.cfg.max_agents,
            });
        }
        let added = new_bytes
            + new.iter().map(|id| Track::bytes(id, 0)).sum::<usize>()
            + frame.agents.len() * POINT_BYTES;
        let needed = self.memory + added;
        if needed > self.cfg.max_memory_bytes {
            return Err(StreamError::Memory {
                needed,
                max: self.cfg.max_memory_bytes,
            });
        }
        Ok(())
    }

    /// Drops the streams without a frame for `idle_timeout_s` (wall clock); how many.
    pub fn expire_idle(&mut self, now: Instant) -> usize {
        let idle = std::time::Duration::from_secs_f64(self.cfg.idle_timeout_s);
        let before = self.streams.len();
        let mut freed = 0;
        self.streams.retain(|_, s| {
            let keep = now.saturating_duration_since(s.last_frame) < idle;
            if !keep {
                freed += s.bytes;
            }
            keep
        });
        self.memory -= freed;
        before - self.streams.len()
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use neurosym_proto::{ErrorCode, ObservedAgent};

    use super::*;

    fn frame(seq: u64, stamp: f64, agents: &[(&str, f64)]) -> Observation {
        let agents = agents
            .iter()
            .map(|&(id, x)| ObservedAgent::pedestrian(id, x, 0.0));
        Observation::new(seq, stamp, "map", agents.collect())
    }

    fn table(tweak: impl FnOnce(&mut StreamConfig)) -> StreamTable {
        let mut cfg = StreamConfig::default();
        tweak(&mut cfg);
        StreamTable::new(cfg, Limits::default())
    }

    #[test]
    fn history_accumulates_is_bounded_and_forecasts_list_the_frame_agents() {
        let mut t = table(|c| {
            c.history_s = 1.0;
            c.agent_timeout_s = 0.5;
        });
        let now = Instant::now();
        for i in 0..6 {
            let stamp = 10.0 + 0.4 * i as f64;
            let agents: &[(&str, f64)] = if i < 2 {
                &[("a", i as f64), ("b", 5.0)]
            } else {
                &[("a", i as f64)]
            };
            let out = t
                .ingest("s", &frame(i, stamp, agents), now)
                .expect("accepted");
            let due = out.due.expect("every frame is due by default");
            assert_eq!(due.model, "default");
            assert_eq!(due.snapshot.request_id, format!("s/{i}"));
            let ids: Vec<&str> = due.snapshot.agents.iter().map(|a| a.id.as_str()).collect();
            assert_eq!(ids, if i < 2 { vec!["a", "b"] } else { vec!["a"] });
            let times: Vec<f64> = due.snapshot.agents[0].history.iter().map(|p| p.t).collect();
            // The last 1.0 s: at most 3 points 0.4 s apart.
            assert_eq!(times.len(), (i as usize + 1).min(3), "frame {i}: {times:?}");
            assert_eq!(times.last(), Some(&stamp));
            // b is last seen at frame 1 (10.4) and dropped once 0.5 s older (frame 3, 11.2).
            assert_eq!(out.expired_agents, usize::from(i == 3), "frame {i}");
        }
        assert_eq!((t.streams(), t.agents()), (1, 1));
        assert!(t.memory() > 0);
    }

    #[test]
    fn an_agent_back_after_its_timeout_starts_a_new_history() {
        let mut t = table(|c| c.agent_timeout_s = 1.0);
        let now = Instant::now();
        t.ingest("s", &frame(0, 10.0, &[("a", 0.0)]), now)
            .expect("accepted");
        t.ingest("s", &frame(1, 10.4, &[("a", 0.4)]), now)
            .expect("accepted");
        // No frame at all for 2 s, then `a` again: its old points are not its history.
        let out = t
            .ingest("s", &frame(2, 12.4, &[("a", 9.0)]), now)
            .expect("accepted");
        let history = &out.due.expect("due").snapshot.agents[0].history;
        assert_eq!(history.len(), 1);
        assert_eq!(history[0].x, 9.0);
    }

    #[test]
    fn refused_frames_leave_the_stream_unchanged() {
        let mut t = table(|c| {
            c.max_streams = 1;
            c.max_agents = 2;
        });
        let now = Instant::now();
        t.ingest("s", &frame(0, 1.0, &[("a", 0.0)]), now)
            .expect("first");
        let memory = t.memory();
        let code = |r: Result<Ingested, StreamError>| r.expect_err("refused").code();
        assert_eq!(
            code(t.ingest("s", &frame(1, 1.0, &[("a", 1.0)]), now)),
            ErrorCode::BadRequest,
            "same stamp"
        );
        let mut moved = frame(1, 2.0, &[("a", 1.0)]);
        moved.frame_id = "odom".into();
        assert_eq!(code(t.ingest("s", &moved, now)), ErrorCode::BadRequest);
        assert_eq!(
            code(t.ingest("s", &frame(1, 2.0, &[("b", 0.0), ("c", 0.0)]), now)),
            ErrorCode::BadRequest,
            "a, b, c: three agents"
        );
        assert_eq!(
            code(t.ingest("other", &frame(0, 1.0, &[("a", 0.0)]), now)),
            ErrorCode::Overloaded,
            "a second stream"
        );
        assert_eq!(
            code(t.ingest("s", &frame(1, 2.0, &[("a", f64::NAN)]), now)),
            ErrorCode::BadRequest
        );
        assert_eq!(
            code(t.ingest("s", &frame(1, 2.0, &[("a", 0.0), ("a", 1.0)]), now)),
            ErrorCode::BadRequest,
            "duplicate id"
        );
        let mut bad_model = frame(1, 2.0, &[("a", 1.0)]);
        bad_model.model = Some("a/b".into());
        assert_eq!(code(t.ingest("s", &bad_model, now)), ErrorCode::BadRequest);
        assert_eq!((t.agents(), t.memory()), (1, memory));
        assert!(t.ingest("s", &frame(1, 2.0, &[("a", 1.0)]), now).is_ok());
    }

    #[test]
    fn memory_is_bounded_and_idle_streams_free_it() {
        let mut t = table(|c| c.max_memory_bytes = 2 * STREAM_BYTES);
        let now = Instant::now();
        t.ingest("s1", &frame(0, 1.0, &[("a", 0.0)]), now)
            .expect("fits");
        let err = t
            .ingest("s2", &frame(0, 1.0, &[("a", 0.0)]), now)
            .expect_err("over the limit");
        assert!(matches!(err, StreamError::Memory { .. }), "{err}");
        let later = now + Duration::from_secs(61);
        assert_eq!(t.expire_idle(later), 1);
        assert_eq!((t.streams(), t.memory()), (0, 0));
        t.ingest("s2", &frame(0, 1.0, &[("a", 0.0)]), later)
            .expect("room again");
    }

    #[test]
    fn a_forecast_interval_thins_the_forecasts() {
        let mut t = table(|c| c.forecast_interval_s = 1.0);
        let now = Instant::now();
        let due: Vec<bool> = (0..6)
            .map(|i| {
                let f = frame(i, 0.4 * i as f64, &[("a", i as f64)]);
                t.ingest("s", &f, now).expect("ok").due.is_some()
            })
            .collect();
        // Stamps 0, 0.4, 0.8, 1.2, 1.6, 2.0: due at 0, 1.2 (>= 1 s later), then 2.4 would be next.
        assert_eq!(due, [true, false, false, true, false, false]);
    }
}
