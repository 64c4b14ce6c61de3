//! The ROS 2 thread: reads the input topics' messages in arrival order, checks their type,
//! decodes them, adds their people to the histories (the streaming mode's [`StreamTable`], one
//! history per input topic) and hands due forecasts to the predict queue (latest per topic).
//! Every message that is not taken is counted under its cause.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use neurosym_proto::{Observation, ObservedAgent, PredictOptions};
use neurosym_ros2::attachment::Attachment;
use zenoh::bytes::ZBytes;

use crate::config::ServeConfig;
use crate::queue::{BatchQueue, Popped};
use crate::ros2::counters::{Cause, Ros2Counters};
use crate::ros2::input::{self, Scene};
use crate::ros2::outbox::{Ros2Outbox, Ros2Reply};
use crate::ros2::predicted::InputContext;
use crate::ros2::topic::InputTopic;
use crate::ros2::tracks::{Seen, TrackIds};
use crate::stream::{Due, ForecastSink, StreamError, StreamRequest, StreamTable, Submitted};

/// How often idle tracks are looked for.
const EXPIRY_TICK: Duration = Duration::from_millis(500);

/// A message as received, not yet decoded.
#[derive(Debug)]
pub struct RawMessage {
    /// Which input topic (an index into the thread's topics).
    pub topic: usize,
    /// The key it came on.
    pub key: String,
    /// The payload.
    pub payload: ZBytes,
    /// Its attachment, if any.
    pub attachment: Option<Attachment>,
    /// When it arrived.
    pub arrived: Instant,
}

/// What the ROS 2 thread uses.
#[derive(Debug)]
pub struct Ingest<'a> {
    /// The service configuration.
    pub cfg: &'a ServeConfig,
    /// The input topics.
    pub topics: &'a [InputTopic],
    /// Messages in.
    pub inbox: &'a BatchQueue<RawMessage>,
    /// Forecasts out: the predict queue.
    pub sink: &'a dyn ForecastSink,
    /// The publishers.
    pub outbox: &'a Arc<Ros2Outbox>,
    /// Counters.
    pub counters: &'a Ros2Counters,
}

impl Ingest<'_> {
    /// Reads messages until the inbox is closed and drained.
    pub fn run(&self) {
        let mut table = StreamTable::new(self.cfg.stream, self.cfg.limits);
        let mut ids: Vec<TrackIds> = self.topics.iter().map(|_| TrackIds::default()).collect();
        let mut last_expiry = Instant::now();
        loop {
            match self.inbox.pop_timeout(EXPIRY_TICK) {
                Popped::Item(msg) => self.handle(&mut table, &mut ids[msg.topic], msg),
                Popped::Empty => {}
                Popped::Closed => break,
            }
            if last_expiry.elapsed() >= EXPIRY_TICK {
                last_expiry = Instant::now();
                table.expire_idle(last_expiry);
            }
            let tracks: usize = ids.iter().map(TrackIds::len).sum();
            self.counters.tracks.store(tracks as u64, Ordering::Relaxed);
        }
    }

    fn handle(&self, table: &mut StreamTable, ids: &mut TrackIds, msg: RawMessage) {
        let topic = &self.topics[msg.topic];
        let name = topic.kind.name();
        if let Err(what) = topic.check_key(&msg.key) {
            return self.counters.refused(name, Cause::WrongType, 1, &what);
        }
        let payload = msg.payload.to_bytes();
        let scene = match input::decode(topic.kind, &payload, &self.cfg.ros2.labels) {
            Ok(scene) => scene,
            Err(e) => return self.counters.refused(name, Cause::BadCdr, 1, &e),
        };
        self.counters.refused(
            name,
            Cause::UnknownLabel,
            scene.unknown_label,
            &"an object's label is not one TrackedObjects defines",
        );
        self.counters.refused(
            name,
            Cause::BadValue,
            scene.bad_value,
            &"an object's position is not finite, or its id repeats in the message",
        );
        let stamp = scene.header.stamp.seconds();
        let (frame, input, seen) = self.frame(scene, ids, &msg, stamp);
        let restarted = seen.iter().filter(|s| s.restarted).count();
        if frame.agents.is_empty() {
            // Nobody to forecast: the planner still gets this message's (empty) prediction.
            ids.forget_before(stamp - self.cfg.stream.agent_timeout_s);
            self.counters.accepted(name, 0, input.ignored, 0);
            return self.outbox.publish_nobody(topic.robot, &input.context);
        }
        match table.ingest(&topic.history, &frame, Instant::now()) {
            Ok(ingested) => {
                ids.keep(seen);
                ids.forget_before(stamp - self.cfg.stream.agent_timeout_s);
                self.counters
                    .accepted(name, frame.agents.len(), input.ignored, restarted);
                if let Some(due) = ingested.due {
                    self.queue_forecast(topic, due, input.context, msg.arrived);
                }
            }
            Err(e) => {
                let cause = match e {
                    StreamError::OutOfOrder { .. } => Cause::OutOfOrder,
                    StreamError::FrameChanged { .. } => Cause::FrameChanged,
                    _ => Cause::Limit,
                };
                self.counters.refused(name, cause, 1, &e);
            }
        }
    }

    /// Hands `due` to the predict queue, in the place of the topic's waiting forecast (counted
    /// as superseded); its reply publishes on `topic`'s robot's outputs.
    fn queue_forecast(&self, topic: &InputTopic, due: Due, input: InputContext, arrived: Instant) {
        let reply = Ros2Reply {
            outbox: self.outbox.clone(),
            robot: topic.robot,
            input,
        };
        let request = StreamRequest::new(
            topic.history.clone(),
            due.snapshot,
            arrived,
            Box::new(reply),
        );
        if self.sink.submit(request, due.model) == Submitted::ReplacedStale {
            self.counters
                .forecasts_dropped
                .fetch_add(1, Ordering::Relaxed);
        }
    }

    /// The message's people as a stream frame (history ids after the jump rule, kept only if
    /// the frame is accepted), and what the output carries over.
    fn frame(
        &self,
        scene: Scene,
        ids: &TrackIds,
        msg: &RawMessage,
        stamp: f64,
    ) -> (Observation, Taken, Vec<Seen>) {
        let ros2 = &self.cfg.ros2;
        let mut seen = Vec::with_capacity(scene.people.len());
        let mut agents = Vec::with_capacity(scene.people.len());
        let mut people = Vec::with_capacity(scene.people.len());
        for person in scene.people {
            let p = person.position();
            let track = ids.id(&person.track, p.x, p.y, stamp, ros2.jump_distance_m);
            let id = track.id.clone();
            seen.push(track);
            agents.push(ObservedAgent::pedestrian(id.clone(), p.x, p.y));
            people.push((id, person));
        }
        let seq = msg
            .attachment
            .map_or(0, |a| a.sequence_number.max(0) as u64);
        let frame = Observation {
            model: Some(ros2.model.clone()),
            options: PredictOptions {
                modes: Some(ros2.paths),
                seed: ros2.seed,
                ..PredictOptions::default()
            },
            ..Observation::new(seq, stamp, scene.header.frame_id.clone(), agents)
        };
        let taken = Taken {
            ignored: scene.ignored,
            context: InputContext {
                header: scene.header,
                people,
            },
        };
        (frame, taken, seen)
    }
}

/// What a message's people leave for the output.
#[derive(Debug)]
struct Taken {
    ignored: usize,
    context: InputContext,
}
