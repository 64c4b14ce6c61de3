//! The ROS 2 interface: the server as a ROS 2 node that robots using `rmw_zenoh_cpp` reach with
//! no bridge (docs/ros2.md). Tracked people come in on the robot's topics
//! (`autoware_perception_msgs/TrackedObjects`, `people_msgs/People`), predicted paths with
//! confidences go out (`autoware_perception_msgs/PredictedObjects`, and a
//! `visualization_msgs/MarkerArray` for RViz), on rmw_zenoh's keys, payloads and attachments
//! (`neurosym-ros2`). The node, its subscriptions and publishers are in the ROS graph through
//! liveliness tokens.
//!
//! # One forecast path
//!
//! The subscriber callbacks only queue the raw message (an inbox dropping its oldest when
//! full). One thread ([`ingest`]) decodes, keeps each person's history in the streaming mode's
//! table (its history length, limits and expiry) and hands due forecasts to the predict queue,
//! latest per topic, as a [`StreamRequest`](crate::stream::StreamRequest) whose reply
//! publishes the outputs: the workers batch them with every other request.

mod counters;
mod ingest;
mod input;
mod node;
mod outbox;
mod predicted;
mod topic;
mod tracks;

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use neurosym_proto::Ros2Stats;
use neurosym_ros2::attachment::Attachment;
use tracing::{error, info, warn};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;

use crate::config::ServeConfig;
use crate::queue::BatchQueue;
use crate::stats::ServerStats;
use crate::stream::{ForecastSink, Owners};
use counters::{Cause, Ros2Counters};
use ingest::{Ingest, RawMessage};
use node::NodePlan;
use outbox::Ros2Outbox;
use topic::InputTopic;

/// The running ROS 2 interface: its subscribers, tokens and thread.
pub struct Ros2Service {
    inbox: Arc<BatchQueue<RawMessage>>,
    counters: Arc<Ros2Counters>,
    thread: Mutex<Option<JoinHandle<()>>>,
    subscribers: Mutex<Vec<Subscriber<()>>>,
    tokens: Mutex<Vec<LivelinessToken>>,
}

impl std::fmt::Debug for Ros2Service {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Service").finish_non_exhaustive()
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Ros2Service {
    /// Starts the interface when `ros2.enabled` (else only its zero counters exist): the
    /// thread that hands forecasts to `sink`, the subscribers, and the graph tokens.
    pub async fn start(
        session: &zenoh::Session,
        cfg: Arc<ServeConfig>,
        sink: Arc<dyn ForecastSink>,
        stats: Arc<ServerStats>,
    ) -> anyhow::Result<Self> {
        let ros2 = &cfg.ros2;
        let counters = Arc::new(Ros2Counters::new(
            ros2.enabled,
            stats,
            Duration::from_secs_f64(ros2.log_interval_s),
        ));
        let service = Self {
            inbox: Arc::new(BatchQueue::new(cfg.stream.inbox_capacity.get())),
            counters: counters.clone(),
            thread: Mutex::new(None),
            subscribers: Mutex::new(Vec::new()),
            tokens: Mutex::new(Vec::new()),
        };
        if !ros2.enabled {
            return Ok(service);
        }
        let plan = NodePlan::new(ros2, session.zid().to_string())?;
        let outbox = Arc::new(Ros2Outbox {
            session: session.clone(),
            robots: plan.outputs,
            marker_lifetime_s: ros2.marker_lifetime_s,
            counters: counters.clone(),
        });
        service.spawn(cfg.clone(), plan.inputs.clone(), sink, outbox)?;
        let owners = Arc::new(Owners::start(session, &session.zid().to_string()).await?);
        service.subscribe(session, &plan.inputs, &owners).await?;
        service.join_graph(session, &plan.tokens).await?;
        info!(
            node = %format!("{}/{}", ros2.namespace.trim_end_matches('/'), ros2.node_name),
            distro = ?ros2.distro,
            domain = ros2.domain_id,
            inputs = %plan.inputs.iter().map(|t| t.fqn.as_str()).collect::<Vec<_>>().join(", "),
            "ROS 2 interface up"
        );
        Ok(service)
    }

    /// Subscribes to every input topic (every type on it: wrong ones are counted), taking the
    /// messages of the topics this replica owns (`owners`: one replica per topic).
    async fn subscribe(
        &self,
        session: &zenoh::Session,
        inputs: &[InputTopic],
        owners: &Arc<Owners>,
    ) -> anyhow::Result<()> {
        for (index, topic) in inputs.iter().enumerate() {
            let (inbox, counters, name) =
                (self.inbox.clone(), self.counters.clone(), topic.kind.name());
            let (owners, fqn) = (owners.clone(), topic.fqn.clone());
            let key = topic.subscription_key();
            let subscriber = session
                .declare_subscriber(&key)
                .callback(move |sample| {
                    if owners.owns(&fqn) {
                        on_message(&inbox, &counters, index, name, sample);
                    } else {
                        counters.received(name);
                        counters.elsewhere(name);
                    }
                })
                .await
                .map_err(|e| anyhow!("cannot subscribe to {key}: {e}"))?;
            lock(&self.subscribers).push(subscriber);
        }
        Ok(())
    }

    /// Declares the node's and its entities' liveliness tokens (the ROS graph).
    async fn join_graph(&self, session: &zenoh::Session, tokens: &[String]) -> anyhow::Result<()> {
        for token in tokens {
            let declared = session
                .liveliness()
                .declare_token(token)
                .await
                .map_err(|e| anyhow!("cannot declare the ROS graph token {token}: {e}"))?;
            lock(&self.tokens).push(declared);
        }
        Ok(())
    }

    fn spawn(
        &self,
        cfg: Arc<ServeConfig>,
        topics: Vec<InputTopic>,
        sink: Arc<dyn ForecastSink>,
        outbox: Arc<Ros2Outbox>,
    ) -> anyhow::Result<()> {
        let (inbox, counters) = (self.inbox.clone(), self.counters.clone());
        let thread = std::thread::Builder::new()
            .name("neurosym-ros2".into())
            .spawn(move || {
                Ingest {
                    cfg: &cfg,
                    topics: &topics,
                    inbox: &inbox,
                    sink: sink.as_ref(),
                    outbox: &outbox,
                    counters: &counters,
                }
                .run()
            })
            .context("cannot start the ROS 2 thread")?;
        *lock(&self.thread) = Some(thread);
        Ok(())
    }

    /// Counters for the stats reply.
    pub fn stats(&self) -> Ros2Stats {
        self.counters.summary()
    }

    /// Leaves the graph, unsubscribes, lets the thread queue what was received, and waits for
    /// it (call it before the predict queue closes, so those forecasts are still served).
    pub async fn stop(&self) {
        let tokens = std::mem::take(&mut *lock(&self.tokens));
        for token in tokens {
            if let Err(e) = token.undeclare().await {
                warn!(cause = %e, "undeclaring a ROS graph token failed");
            }
        }
        let subscribers = std::mem::take(&mut *lock(&self.subscribers));
        for subscriber in subscribers {
            if let Err(e) = subscriber.undeclare().await {
                warn!(cause = %e, "unsubscribing from a ROS 2 topic failed");
            }
        }
        self.inbox.close();
        let thread = lock(&self.thread).take();
        if let Some(thread) = thread {
            let joined = tokio::task::spawn_blocking(move || thread.join().is_ok()).await;
            if !matches!(joined, Ok(true)) {
                error!("the ROS 2 thread panicked");
            }
        }
    }
}

impl Drop for Ros2Service {
    /// A service dropped without `stop` (a failed start) still lets its thread exit.
    fn drop(&mut self) {
        self.inbox.close();
    }
}

/// The subscriber callback: count, and queue the raw message (dropping the oldest when full).
fn on_message(
    inbox: &BatchQueue<RawMessage>,
    counters: &Ros2Counters,
    topic: usize,
    name: &str,
    sample: Sample,
) {
    counters.received(name);
    let message = RawMessage {
        topic,
        key: sample.key_expr().as_str().to_string(),
        attachment: sample
            .attachment()
            .and_then(|a| Attachment::decode(&a.to_bytes())),
        payload: sample.payload().clone(),
        arrived: Instant::now(),
    };
    if inbox.push_dropping_oldest(message).is_some() {
        counters.refused(
            name,
            Cause::Dropped,
            1,
            &"the inbox was full; the oldest message was dropped",
        );
    }
}
