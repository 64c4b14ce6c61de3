//! The stream thread: reads frames from the inbox in arrival order, decodes them, adds them to
//! the [`StreamTable`] (or publishes why not), puts due forecasts into the predict queue (a newer
//! forecast of a stream replaces its waiting one), and drops idle streams. It owns the table, so
//! histories need no lock.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use neurosym_proto::{Codec, DecodeLimits, Observation};
use zenoh::bytes::ZBytes;

use crate::config::ServeConfig;
use crate::error::ServeError;
use crate::queue::{BatchQueue, Popped};
use crate::stream::counters::{StreamCounters, add};
use crate::stream::outbox::Outbox;
use crate::stream::request::{StreamReply, StreamRequest};
use crate::stream::sink::{ForecastSink, Submitted};
use crate::stream::table::{Due, StreamTable};

/// How often idle streams are looked for.
const EXPIRY_TICK: Duration = Duration::from_millis(500);

/// A frame as received, not yet decoded.
#[derive(Debug)]
pub struct RawFrame {
    /// The stream, from the key.
    pub stream: String,
    /// The payload.
    pub payload: ZBytes,
    /// Its codec.
    pub codec: Codec,
    /// When it arrived.
    pub arrived: Instant,
}

/// What the stream thread uses.
#[derive(Debug)]
pub struct Ingest<'a> {
    /// The service configuration.
    pub cfg: &'a ServeConfig,
    /// Frames in.
    pub inbox: &'a BatchQueue<RawFrame>,
    /// Forecasts out: the predict queue.
    pub sink: &'a dyn ForecastSink,
    /// Errors out.
    pub outbox: &'a Outbox,
    /// Counters.
    pub counters: &'a StreamCounters,
}

impl Ingest<'_> {
    /// Reads frames until the inbox is closed and drained.
    pub fn run(&self) {
        let mut table = StreamTable::new(self.cfg.stream, self.cfg.limits);
        let mut last_expiry = Instant::now();
        loop {
            match self.inbox.pop_timeout(EXPIRY_TICK) {
                Popped::Item(frame) => self.handle(&mut table, frame),
                Popped::Empty => {}
                Popped::Closed => break,
            }
            if last_expiry.elapsed() >= EXPIRY_TICK {
                last_expiry = Instant::now();
                add(
                    &self.counters.streams_expired,
                    table.expire_idle(last_expiry),
                );
            }
            self.gauges(&table);
        }
    }

    fn handle(&self, table: &mut StreamTable, raw: RawFrame) {
        let limits = DecodeLimits::new(self.cfg.limits.max_payload_bytes);
        let frame = match raw
            .codec
            .decode::<Observation>(&raw.payload.to_bytes(), &limits)
        {
            Ok(frame) => frame,
            Err(e) => {
                add(&self.counters.rejected, 1);
                let err = ServeError::Decode(e).into();
                return self.outbox.error(&raw.stream, raw.codec, "", &err);
            }
        };
        match table.ingest(&raw.stream, &frame, Instant::now()) {
            Ok(ingested) => {
                add(&self.counters.accepted, 1);
                add(&self.counters.agents_expired, ingested.expired_agents);
                if let Some(due) = ingested.due {
                    self.queue_forecast(raw, due);
                }
            }
            Err(e) => {
                add(&self.counters.rejected, 1);
                let request_id = format!("{}/{}", raw.stream, frame.seq);
                self.outbox.error(&raw.stream, raw.codec, &request_id, &e);
            }
        }
    }

    /// Hands the forecast `due` of `raw`'s stream to the predict queue, in place of the
    /// stream's waiting one (counted as dropped); a refused one was published as an error.
    fn queue_forecast(&self, raw: RawFrame, due: Due) {
        let reply = StreamReply {
            stream: raw.stream.clone(),
            codec: raw.codec,
            outbox: self.outbox.clone(),
        };
        let request = StreamRequest::new(raw.stream, due.snapshot, raw.arrived, Box::new(reply));
        if self.sink.submit(request, due.model) == Submitted::ReplacedStale {
            add(&self.counters.forecasts_dropped, 1);
        }
    }

    fn gauges(&self, table: &StreamTable) {
        let c = self.counters;
        c.streams.store(table.streams() as u64, Ordering::Relaxed);
        c.agents.store(table.agents() as u64, Ordering::Relaxed);
        c.memory.store(table.memory() as u64, Ordering::Relaxed);
    }
}
