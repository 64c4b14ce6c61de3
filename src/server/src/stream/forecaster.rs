//! The stream workers: dedicated OS threads that take the due forecasts from the [`Mailbox`],
//! run them through predict's own `prepare`, forward and `forecast` (so a stream's forecast is
//! what a predict query of the same snapshot answers), and publish them.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use neurosym_proto::{Codec, Forecast, Timings};
use tracing::error;

use crate::config::ServeConfig;
use crate::error::ServeError;
use crate::forecast::forecast;
use crate::prepare::prepare;
use crate::registry::ModelRegistry;
use crate::stats::micros;
use crate::stream::error::StreamError;
use crate::stream::mailbox::Mailbox;
use crate::stream::outbox::Outbox;
use crate::stream::table::Due;

/// A due forecast waiting for a worker.
#[derive(Debug)]
pub struct Pending {
    /// The snapshot and model.
    pub due: Due,
    /// The codec of the frame, and of what is published for it.
    pub codec: Codec,
    /// When the frame arrived.
    pub arrived: Instant,
}

/// What a stream worker uses.
#[derive(Debug)]
pub struct Forecaster<'a> {
    /// The service configuration.
    pub cfg: &'a ServeConfig,
    /// The served models.
    pub registry: &'a ModelRegistry,
    /// The due forecasts.
    pub mailbox: &'a Mailbox<Pending>,
    /// Where forecasts and errors go.
    pub outbox: &'a Outbox,
}

impl Forecaster<'_> {
    /// Serves the mailbox until it is closed and empty.
    pub fn work(&self) {
        while let Some((stream, pending)) = self.mailbox.take() {
            let (codec, arrived) = (pending.codec, pending.arrived);
            let request_id = pending.due.snapshot.request_id.clone();
            let result = catch_unwind(AssertUnwindSafe(|| self.run(&pending.due, arrived)))
                .unwrap_or_else(|_| {
                    error!(stream, "a stream forecast panicked");
                    Err(ServeError::Internal("the stream forecast panicked (a bug)".into()).into())
                });
            match result {
                Ok(f) => self.outbox.forecast(&stream, codec, f, arrived),
                Err(e) => self.outbox.forecast_error(&stream, codec, &request_id, &e),
            }
        }
    }

    /// The forecast of `due`, as predict answers it.
    fn run(&self, due: &Due, arrived: Instant) -> Result<Forecast, StreamError> {
        let queue_us = micros(Instant::now().saturating_duration_since(arrived));
        let catalog = self.registry.snapshot();
        let model = catalog
            .resolve(&due.model)
            .ok_or_else(|| ServeError::UnknownModel {
                name: due.model.clone(),
                available: catalog.names(),
            })?;
        let prepared = prepare(&due.snapshot, model, self.cfg)?;
        let spec = model.predictor.spec();
        let started = Instant::now();
        let predicted = model.predictor.predict_batch(&[prepared.job()]);
        let inference_us = micros(started.elapsed());
        let prediction = match predicted {
            Ok(mut p) if p.len() == 1 => p.remove(0),
            Ok(p) => {
                return Err(
                    ServeError::Internal(format!("{} predictions for 1 job", p.len())).into(),
                );
            }
            Err(source) => {
                return Err(ServeError::Inference {
                    model: spec.name.clone(),
                    version: spec.version.clone(),
                    source: Box::new(source),
                }
                .into());
            }
        };
        let timings = Timings {
            queue_us,
            inference_us,
            total_us: 0,
            batch_size: 1,
        };
        Ok(forecast(
            &due.snapshot,
            prepared,
            &prediction,
            spec,
            timings,
        )?)
    }
}
