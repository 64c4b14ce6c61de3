//! `Ros2Outbox`: what the ROS 2 interface publishes, as an rmw_zenoh publisher would: the CDR
//! payload on the topic's exact key, with the 33-byte attachment (sequence number, wall-clock
//! stamp, the publisher's GID) a ROS subscriber requires.

use std::sync::Arc;
use std::sync::atomic::{AtomicI64, Ordering};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use neurosym_proto::Forecast;
use neurosym_ros2::attachment::Attachment;
use neurosym_ros2::cdr;
use neurosym_ros2::msg::predicted::PredictedObjects;
use serde::Serialize;
use tracing::{debug, warn};
use zenoh::Wait;

use crate::error::ServeError;
use crate::reply::error_code;
use crate::ros2::counters::Ros2Counters;
use crate::ros2::predicted::{InputContext, markers, predicted_objects};
use crate::stats::micros;
use crate::stream::Reply;

/// One output topic: its key, GID and sequence counter.
#[derive(Debug)]
pub struct Output {
    /// The exact key.
    pub key: String,
    /// The publisher's GID (from its graph token).
    pub gid: [u8; 16],
    seq: AtomicI64,
}

impl Output {
    /// The output on `key` with `gid`; its first message is number 1.
    pub fn new(key: String, gid: [u8; 16]) -> Self {
        Self {
            key,
            gid,
            seq: AtomicI64::new(0),
        }
    }

    fn attachment(&self) -> Attachment {
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX));
        Attachment {
            sequence_number: self.seq.fetch_add(1, Ordering::Relaxed) + 1,
            source_timestamp: now,
            gid: self.gid,
        }
    }
}

/// One robot's outputs.
#[derive(Debug)]
pub struct RobotOutputs {
    /// `PredictedObjects` out.
    pub predicted: Output,
    /// `MarkerArray` out, if any.
    pub markers: Option<Output>,
}

/// The interface's publishers over one session.
#[derive(Debug)]
pub struct Ros2Outbox {
    /// The session.
    pub session: zenoh::Session,
    /// Every robot's outputs.
    pub robots: Vec<RobotOutputs>,
    /// `ros2.marker_lifetime_s`.
    pub marker_lifetime_s: f64,
    /// Counters.
    pub counters: Arc<Ros2Counters>,
}

impl Ros2Outbox {
    /// Publishes robot `robot`'s outputs of `forecast` for `input`, which arrived at `arrived`.
    pub fn publish(
        &self,
        robot: usize,
        forecast: &Forecast,
        input: &InputContext,
        arrived: Instant,
    ) {
        self.publish_predicted(robot, &predicted_objects(forecast, input));
        let model = &forecast.model.name;
        let total_us = micros(arrived.elapsed());
        self.counters.forecasts.record_outcome(model, None);
        self.counters
            .forecasts
            .record_request(model, total_us, forecast.timings.queue_us);
    }

    /// Publishes the prediction of a message with nobody to forecast: no objects, no paths.
    pub fn publish_nobody(&self, robot: usize, input: &InputContext) {
        self.publish_predicted(
            robot,
            &PredictedObjects {
                header: input.header.clone(),
                objects: Vec::new(),
            },
        );
    }

    fn publish_predicted(&self, robot: usize, predicted: &PredictedObjects) {
        let Some(outputs) = self.robots.get(robot) else {
            return warn!(robot, "no outputs for this robot");
        };
        self.put(&outputs.predicted, predicted);
        if let Some(out) = &outputs.markers {
            self.put(out, &markers(predicted, self.marker_lifetime_s));
        }
    }

    /// Counts and logs a forecast that failed (ROS topics have no error channel).
    pub fn failed(&self, request_id: &str, err: &ServeError) {
        let code = error_code(err);
        self.counters.forecasts.record_outcome("", Some(code));
        debug!(request_id, code = %code, "ROS 2 forecast failed: {err}");
    }

    fn put<T: Serialize>(&self, out: &Output, message: &T) {
        let bytes = match cdr::encode(message) {
            Ok(bytes) => bytes,
            Err(e) => return warn!(key = %out.key, "cannot encode a ROS 2 message: {e}"),
        };
        let attachment = out.attachment().encode().to_vec();
        if let Err(e) = self
            .session
            .put(&out.key, bytes)
            .attachment(attachment)
            .wait()
        {
            warn!(cause = %e, key = %out.key, "publishing failed");
        }
    }
}

/// A ROS 2 message's forecast reply: its outputs, for the people of its input.
#[derive(Debug)]
pub struct Ros2Reply {
    /// The publishers.
    pub outbox: Arc<Ros2Outbox>,
    /// The robot whose outputs carry the answer.
    pub robot: usize,
    /// The input's people and header.
    pub input: InputContext,
}

impl Reply for Ros2Reply {
    fn forecast(self: Box<Self>, forecast: Forecast, arrived: Instant) {
        self.outbox
            .publish(self.robot, &forecast, &self.input, arrived);
    }

    fn error(self: Box<Self>, request_id: &str, err: ServeError) {
        self.outbox.failed(request_id, &err);
    }
}
