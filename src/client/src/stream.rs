//! `StreamHandle`: one stream of the streaming mode. It publishes frames ([`Observation`]) on
//! `neurosym/v1/observe/<stream>` and receives what the server publishes for them on
//! `neurosym/v1/forecast/<stream>/**`: forecasts, and error replies on
//! `neurosym/v1/forecast/<stream>/error`.

use std::time::Duration;

use neurosym_proto::{Codec, DecodeLimits, ErrorReply, Forecast, Message, Observation, keys};
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;

use crate::error::{ClientError, Result};

/// What the server published for a stream.
#[derive(Debug, Clone, PartialEq)]
pub enum StreamEvent {
    /// The forecast of a frame (its `request_id` is `<stream>/<seq>`).
    Forecast(Box<Forecast>),
    /// A refused frame or a failed forecast.
    Error(ErrorReply),
}

/// One stream: its publisher and the subscriber of its forecasts and errors.
#[derive(Debug)]
pub struct StreamHandle {
    name: String,
    codec: Codec,
    limits: DecodeLimits,
    publisher: Publisher<'static>,
    events: Subscriber<FifoChannelHandler<Sample>>,
}

impl StreamHandle {
    /// Opens stream `name` on `session`, publishing in `codec`. Subscribes first, so no event
    /// of the first frame is missed.
    pub async fn open(
        session: &zenoh::Session,
        name: &str,
        codec: Codec,
        limits: DecodeLimits,
    ) -> Result<Self> {
        if !keys::valid_stream_name(name) {
            return Err(ClientError::InvalidStream {
                name: name.to_string(),
            });
        }
        let events_key = format!("{}/**", keys::forecast(name));
        let events = session
            .declare_subscriber(events_key.clone())
            .await
            .map_err(|e| ClientError::zenoh(format!("subscribing to {events_key}"), e))?;
        let key = keys::observe(name);
        let publisher = session
            .declare_publisher(key.clone())
            .encoding(codec.encoding())
            .await
            .map_err(|e| ClientError::zenoh(format!("declaring a publisher on {key}"), e))?;
        Ok(Self {
            name: name.to_string(),
            codec,
            limits,
            publisher,
            events,
        })
    }

    /// The stream's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Publishes one frame.
    pub async fn publish(&self, frame: &Observation) -> Result<()> {
        let bytes = self.codec.encode(frame)?;
        self.publisher.put(bytes).await.map_err(|e| {
            ClientError::zenoh(format!("publishing on {}", keys::observe(&self.name)), e)
        })
    }

    /// The next forecast or error, waiting up to `timeout`; `None` when nothing came.
    pub async fn next(&self, timeout: Duration) -> Result<Option<StreamEvent>> {
        match tokio::time::timeout(timeout, self.events.recv_async()).await {
            Ok(Ok(sample)) => self.decode(&sample).map(Some),
            Ok(Err(e)) => Err(ClientError::zenoh("receiving a stream event", e)),
            Err(_) => Ok(None),
        }
    }

    /// An event that has already arrived, if any (never waits).
    pub fn try_next(&self) -> Result<Option<StreamEvent>> {
        match self.events.try_recv() {
            Ok(Some(sample)) => self.decode(&sample).map(Some),
            Ok(None) => Ok(None),
            Err(e) => Err(ClientError::zenoh("receiving a stream event", e)),
        }
    }

    fn decode(&self, sample: &Sample) -> Result<StreamEvent> {
        let key = sample.key_expr().as_str().to_string();
        let codec = Codec::from_encoding(&sample.encoding().to_string()).unwrap_or(self.codec);
        let bytes = sample.payload().to_bytes();
        let decoded = if key == keys::stream_error(&self.name) {
            codec
                .decode::<ErrorReply>(&bytes, &self.limits)
                .map(StreamEvent::Error)
                .map_err(|source| (ErrorReply::NAME, source))
        } else {
            codec
                .decode::<Forecast>(&bytes, &self.limits)
                .map(|f| StreamEvent::Forecast(Box::new(f)))
                .map_err(|source| (Forecast::NAME, source))
        };
        decoded.map_err(|(what, source)| ClientError::Decode { key, what, source })
    }
}
