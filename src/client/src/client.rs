//! `Client`: the typed async client of the forecast service over one zenoh session.
//!
//! Predict queries go to one replica at a time, in turn, through the per-replica keys of the
//! replicas found by [`Discovery`]; with none known they go to the shared key. A query that
//! times out, finds its replica gone, or is answered `shutting_down`, is sent once more to
//! another replica (the retry budget is [`ClientOptions::retries`]); one answered `overloaded`
//! is sent again after a capped exponential backoff with jitter
//! ([`ClientOptions::backoff`]), to another replica when one is known, as often as the backoff
//! schedule and the predict's deadline allow, costing no retry. Every attempt carries
//! `options.deadline_ms` = its timeout (or the caller's sooner one), so the server drops it
//! unrun once the client has stopped waiting for it. A timeout
//! with no other replica known goes to the same replica again (the query or its reply may have
//! been dropped with a link). A query that reached no replica at all (no reply, no timeout) was
//! in flight nowhere, so sending it again costs no retry; with retries on, the predict is
//! bounded by its deadline instead, `(retries + 2) × timeout`. A query that reached no replica,
//! or whose replica went away during the attempt, while no other replica is known, though some
//! were before, waits up to one timeout for a replica to (re)appear before it is sent again:
//! this is what carries a query over a router restart or the restart of the only replica.
//!
//! A replica with queries out and no reply for a fifth of a second ([`crate::silence`]: a cut
//! link, a frozen host) is passed over by new predicts until it answers again, so only the
//! queries already sent to it wait for their timeout.
//!
//! Every query uses `ConsolidationMode::None`, so the reply is handed over the moment it
//! arrives instead of when the query completes (anchors §5), and takes the first reply: the
//! server sends exactly one.

use std::sync::Arc;
use std::time::Duration;

use neurosym_proto::{
    Codec, DecodeLimits, ErrorCode, Forecast, Health, ModelList, QtcLabels, QtcParams, Snapshot,
    Stats, keys,
};
use tracing::{debug, instrument};
use zenoh::bytes::ZBytes;
use zenoh::query::QueryTarget;

use crate::discovery::Discovery;
use crate::error::{ClientError, Result};
use crate::options::ClientOptions;
use crate::silence::Silences;
use crate::stream::StreamHandle;

mod wire;

/// Extra wait past the query timeout before the client gives up on zenoh's own timeout reply.
const TIMEOUT_GRACE: Duration = Duration::from_millis(200);

/// Where one predict attempt is sent.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Target {
    /// One replica, through `neurosym/v1/replica/<zid>/predict/<model>`.
    Replica(String),
    /// Any replica, through `neurosym/v1/predict/<model>` (zenoh picks the nearest).
    Shared,
}

impl Target {
    /// The predict key of `model` at this target.
    pub fn key(&self, model: &str) -> String {
        match self {
            Target::Replica(zid) => keys::replica_predict(zid, model),
            Target::Shared => keys::predict(model),
        }
    }
}

/// A client of the forecast service. Cheap to clone: clones share the session and the replica
/// set, so one client can serve many concurrent tasks.
#[derive(Debug, Clone)]
pub struct Client {
    inner: Arc<Inner>,
}

#[derive(Debug)]
struct Inner {
    session: zenoh::Session,
    opts: ClientOptions,
    limits: DecodeLimits,
    discovery: Option<Discovery>,
    silences: Silences,
}

impl Client {
    /// A client over an open session. With [`ClientOptions::discovery`] it subscribes to the
    /// replicas' liveliness tokens; the replicas alive now are known shortly after this
    /// returns ([`Client::wait_for_replicas`]), and until then predicts use the shared key.
    pub async fn new(session: zenoh::Session, opts: ClientOptions) -> Result<Self> {
        let discovery = if opts.discovery {
            Some(Discovery::start(&session).await?)
        } else {
            None
        };
        Ok(Self {
            inner: Arc::new(Inner {
                limits: DecodeLimits::new(opts.max_reply_bytes),
                session,
                opts,
                discovery,
                silences: Silences::default(),
            }),
        })
    }

    /// Opens a zenoh session with `config`, then [`Client::new`].
    pub async fn connect(config: zenoh::Config, opts: ClientOptions) -> Result<Self> {
        let session = zenoh::open(config)
            .await
            .map_err(|e| ClientError::zenoh("opening the zenoh session", e))?;
        Self::new(session, opts).await
    }

    /// The zenoh session.
    pub fn session(&self) -> &zenoh::Session {
        &self.inner.session
    }

    /// The options the client was made with.
    pub fn options(&self) -> &ClientOptions {
        &self.inner.opts
    }

    /// The zenoh ids of the replicas known now (empty without discovery).
    pub fn replicas(&self) -> Vec<String> {
        self.inner
            .discovery
            .as_ref()
            .map(Discovery::replicas)
            .unwrap_or_default()
    }

    /// Waits until at least `n` replicas are known or `timeout` passes; returns how many are
    /// known (0 at once without discovery).
    pub async fn wait_for_replicas(&self, n: usize, timeout: Duration) -> usize {
        match &self.inner.discovery {
            Some(discovery) => discovery.wait_for(n, timeout).await,
            None => 0,
        }
    }

    /// Closes the session (for every clone of this client and of the session).
    pub async fn close(self) -> Result<()> {
        self.inner
            .session
            .close()
            .await
            .map_err(|e| ClientError::zenoh("closing the zenoh session", e))
    }

    /// Forecasts `snapshot` with `model` (a model name, an alias, or
    /// [`keys::DEFAULT_MODEL`]), spreading over the replicas and retrying on another one as
    /// described in the module docs.
    #[instrument(level = "debug", skip_all, fields(model = %model, request_id = %snapshot.request_id))]
    pub async fn predict(&self, snapshot: &Snapshot, model: &str) -> Result<Forecast> {
        self.predict_counting(snapshot, model, &mut 0).await
    }

    /// [`Client::predict`], adding the attempts it sent to `attempts` (1 when the first one
    /// answered; more after a timeout, a lost replica, `shutting_down` or `overloaded`): what
    /// the load tester counts as retried.
    pub async fn predict_counting(
        &self,
        snapshot: &Snapshot,
        model: &str,
        attempts: &mut u32,
    ) -> Result<Forecast> {
        check_model(model)?;
        // Each attempt carries its own deadline (its timeout), so the copy is re-encoded.
        let mut wire = snapshot.clone();
        let mut retries_left = self.inner.opts.retries;
        let mut backoff = self.inner.opts.backoff.delays();
        // Attempts that reached no replica cost no retry (unless retries are off), so the whole
        // predict is bounded by time instead (`ClientOptions::predict_bound`): no attempt runs
        // past the deadline.
        let now = tokio::time::Instant::now();
        let deadline = now
            .checked_add(self.inner.opts.predict_bound())
            .unwrap_or_else(|| now + Duration::from_secs(365 * 24 * 3600));
        let mut tried: Vec<String> = Vec::new();
        let mut target = self.pick(&tried);
        loop {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            let timeout = self.inner.opts.timeout.min(left);
            let payload =
                encode_with_deadline(self.inner.opts.codec, snapshot, &mut wire, timeout)?;
            *attempts += 1;
            let err = match self.attempt(&target, model, &payload, timeout).await {
                Ok(forecast) => return Ok(forecast),
                Err(err) => err,
            };
            if self.inner.opts.retries == 0
                || !err.is_retryable_elsewhere()
                || tokio::time::Instant::now() >= deadline
            {
                return Err(err);
            }
            if err.code() == Some(ErrorCode::Overloaded) {
                // Backed off, then sent again (elsewhere when another replica is known), for
                // as long as the schedule and the deadline allow; it costs no retry.
                let Some(delay) = backoff.next() else {
                    return Err(err);
                };
                if tokio::time::Instant::now() + delay >= deadline {
                    return Err(err);
                }
                tokio::time::sleep(delay).await;
                target = self.next_after_overload(target, &mut tried);
                debug!(cause = %err, ?delay, to = ?target, "retrying an overloaded predict");
                continue;
            }
            // A query that no queryable received (`NoReply`: the route was not there, say
            // while a router relays the replicas' declarations again) was not in flight
            // anywhere, so sending it again costs no retry.
            let reached_none = matches!(err, ClientError::NoReply { .. });
            if !reached_none {
                if retries_left == 0 {
                    return Err(err);
                }
                retries_left -= 1;
            }
            if let Target::Replica(zid) = &target {
                tried.push(zid.clone());
            }
            // The attempt reached no replica, or its replica went away meanwhile (a timeout
            // because the router restarted under it, say).
            let gone = reached_none || matches!(&target, Target::Replica(zid) if !self.knows(zid));
            let next = match self.pick(&tried) {
                Target::Shared if gone => {
                    // No other replica is known now, though some were: they may be coming
                    // back (a restarted replica re-declares itself under a new id; a restarted
                    // router drops every token, then relays them again). So the retry waits
                    // up to one timeout for a replica, even one tried already (forecasts are
                    // idempotent); with none, the shared key may still reach a replica not
                    // discovered yet (once: not if that key failed).
                    match self.wait_for_target(&tried, deadline).await {
                        Some(zid) => Target::Replica(zid),
                        None if target == Target::Shared => return Err(err),
                        None => Target::Shared,
                    }
                }
                // A timeout with no other replica known, from a replica still (or again)
                // known: the query or its reply may have been lost with a link (a router
                // restart drops what it was relaying, and the replica can be back before its
                // peers), so it goes to the same replica again.
                Target::Shared if matches!(err, ClientError::Timeout { .. }) => {
                    match self.pick(&[]) {
                        Target::Shared => return Err(err),
                        again => again,
                    }
                }
                // A shutdown with no other replica known: another try would hit the same
                // server again.
                Target::Shared => return Err(err),
                next => next,
            };
            debug!(cause = %err, from = ?target, to = ?next, "retrying the predict elsewhere");
            target = next;
        }
    }

    /// One predict attempt at `target`, without retry.
    pub async fn predict_on(
        &self,
        target: &Target,
        snapshot: &Snapshot,
        model: &str,
    ) -> Result<Forecast> {
        check_model(model)?;
        let timeout = self.inner.opts.timeout;
        let mut wire = snapshot.clone();
        let payload = encode_with_deadline(self.inner.opts.codec, snapshot, &mut wire, timeout)?;
        self.attempt(target, model, &payload, timeout).await
    }

    /// The pairwise QTC states and alpha weights of `snapshot` (`neurosym/v1/qtc`), with the
    /// labelling options of `params` (defaults: the server's default model's settings). One
    /// attempt on any replica, without retry.
    pub async fn label(&self, snapshot: &Snapshot, params: &QtcParams) -> Result<QtcLabels> {
        let codec = self.inner.opts.codec;
        let payload = ZBytes::from(codec.encode(snapshot)?);
        let parameters = params.to_parameters();
        let selector = if parameters.is_empty() {
            keys::QTC.to_string()
        } else {
            format!("{}?{parameters}", keys::QTC)
        };
        let timeout = self.inner.opts.timeout;
        let replies = self
            .query(
                &selector,
                Some((payload, codec)),
                QueryTarget::BestMatching,
                timeout,
            )
            .await?;
        let reply = self.first_reply(keys::QTC, &replies, timeout).await?;
        self.decode_reply::<QtcLabels>(keys::QTC, reply, codec)
    }

    /// Opens stream `name` of the streaming mode over this client's session, in its codec.
    pub async fn open_stream(&self, name: &str) -> Result<StreamHandle> {
        StreamHandle::open(
            &self.inner.session,
            name,
            self.inner.opts.codec,
            self.inner.limits,
        )
        .await
    }

    /// The models served (`neurosym/v1/models`): the first replica's answer (replicas are
    /// expected to serve the same models folder).
    pub async fn models(&self) -> Result<ModelList> {
        let mut lists = self.control::<ModelList>(keys::MODELS, true).await?;
        lists.pop().ok_or_else(|| ClientError::NoReply {
            key: keys::MODELS.to_string(),
        })
    }

    /// The health of every replica that answers within the timeout (`neurosym/v1/health`).
    pub async fn health(&self) -> Result<Vec<Health>> {
        self.control::<Health>(keys::HEALTH, false).await
    }

    /// The stats of one replica (`neurosym/v1/stats/<zid>`).
    pub async fn stats(&self, zid: &str) -> Result<Stats> {
        let key = keys::stats(zid);
        let mut stats = self.control::<Stats>(&key, true).await?;
        stats.pop().ok_or(ClientError::NoReply { key })
    }

    /// The stats of every replica that answers within the timeout (`neurosym/v1/stats/*`).
    pub async fn stats_all(&self) -> Result<Vec<Stats>> {
        self.control::<Stats>(keys::STATS_ANY, false).await
    }

    /// The target of the next attempt: the next replica in turn not yet tried, else the
    /// shared key.
    fn pick(&self, tried: &[String]) -> Target {
        let Some(discovery) = self.inner.discovery.as_ref() else {
            return Target::Shared;
        };
        let known = discovery.replicas();
        self.inner.silences.retain(&known);
        let mut avoid = self.inner.silences.silent(std::time::Instant::now());
        if !avoid.is_empty() {
            avoid.extend_from_slice(tried);
            if let Some(zid) = discovery.next(&avoid) {
                return Target::Replica(zid);
            }
        }
        discovery
            .next(tried)
            .map_or(Target::Shared, Target::Replica)
    }

    /// Where an overloaded attempt at `target` goes after its backoff: the next replica not
    /// tried yet, else (all tried) the next in turn again, else the shared key.
    fn next_after_overload(&self, target: Target, tried: &mut Vec<String>) -> Target {
        if let Target::Replica(zid) = target {
            tried.push(zid);
        }
        match self.pick(tried) {
            Target::Shared => {
                tried.clear();
                self.pick(tried)
            }
            next => next,
        }
    }

    /// Whether `zid` is a known replica now (`true` without discovery: nothing is known to
    /// have gone).
    fn knows(&self, zid: &str) -> bool {
        self.inner
            .discovery
            .as_ref()
            .is_none_or(|d| d.replicas().iter().any(|z| z == zid))
    }

    /// After a query that reached no replica, or whose replica went away: a replica not in
    /// `tried` if one appears within the timeout (and before `deadline`), else one already
    /// tried that is known again. `None` at once without
    /// discovery or when no replica was ever known (no server running: nothing to wait for).
    async fn wait_for_target(
        &self,
        tried: &[String],
        deadline: tokio::time::Instant,
    ) -> Option<String> {
        let discovery = self
            .inner
            .discovery
            .as_ref()
            .filter(|d| d.has_seen_replicas())?;
        let wait = self
            .inner
            .opts
            .timeout
            .min(deadline.saturating_duration_since(tokio::time::Instant::now()));
        match discovery.wait_next(tried, wait).await {
            Some(zid) => Some(zid),
            None => discovery.next(&[]),
        }
    }

    /// One predict query at `target`, waiting up to `timeout` for its reply.
    async fn attempt(
        &self,
        target: &Target,
        model: &str,
        payload: &ZBytes,
        timeout: Duration,
    ) -> Result<Forecast> {
        // Ends the watch even when this future is dropped mid-attempt (a caller's own timeout).
        let watch = match target {
            Target::Replica(zid) => Some(self.inner.silences.watch(zid)),
            Target::Shared => None,
        };
        let result = self.attempt_once(target, model, payload, timeout).await;
        if let Some(watch) = watch {
            // heard from it: a forecast or any reply; a timeout or no route is silence
            watch.end(!matches!(
                result,
                Err(ClientError::Timeout { .. } | ClientError::NoReply { .. })
            ));
        }
        result
    }

    /// The query of [`Client::attempt`].
    async fn attempt_once(
        &self,
        target: &Target,
        model: &str,
        payload: &ZBytes,
        timeout: Duration,
    ) -> Result<Forecast> {
        let key = target.key(model);
        let codec = self.inner.opts.codec;
        let replies = self
            .query(
                &key,
                Some((payload.clone(), codec)),
                QueryTarget::BestMatching,
                timeout,
            )
            .await?;
        let reply = self.first_reply(&key, &replies, timeout).await?;
        self.decode_reply::<Forecast>(&key, reply, codec)
    }
}

/// `snapshot` encoded with `options.deadline_ms` set to `timeout` (or the caller's own deadline
/// when that is sooner), through the reusable copy `wire`.
fn encode_with_deadline(
    codec: Codec,
    snapshot: &Snapshot,
    wire: &mut Snapshot,
    timeout: Duration,
) -> Result<ZBytes> {
    let timeout_ms = u64::try_from(timeout.as_millis()).unwrap_or(u64::MAX);
    wire.options.deadline_ms = Some(
        snapshot
            .options
            .deadline_ms
            .map_or(timeout_ms, |own| own.min(timeout_ms)),
    );
    Ok(ZBytes::from(codec.encode(&*wire)?))
}

fn check_model(model: &str) -> Result<()> {
    if keys::valid_model_name(model) {
        Ok(())
    } else {
        Err(ClientError::InvalidModel {
            name: model.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_build_the_proto_keys() {
        assert_eq!(Target::Shared.key("cv"), "neurosym/v1/predict/cv");
        assert_eq!(
            Target::Replica("ab12".into()).key("default"),
            "neurosym/v1/replica/ab12/predict/default"
        );
        assert!(check_model("cv").is_ok());
        for bad in ["", "a/b", "*", "m?x"] {
            assert!(
                matches!(check_model(bad), Err(ClientError::InvalidModel { .. })),
                "{bad:?}"
            );
        }
    }
}
