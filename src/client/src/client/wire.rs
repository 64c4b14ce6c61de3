//! How one query goes out and its replies come back: the zenoh `get` (no consolidation, so a
//! reply is handed over the moment it arrives), the first reply or every reply of a control
//! query, and decoding a reply or its error (a neurosym `ErrorReply`, zenoh's own timeout, or
//! something foreign) into the client's types.

use std::time::Duration;

use neurosym_proto::{Codec, ErrorReply, Message};
use zenoh::bytes::{Encoding, ZBytes};
use zenoh::handlers::FifoChannelHandler;
use zenoh::query::{ConsolidationMode, QueryTarget, Reply, ReplyError};

use super::{Client, TIMEOUT_GRACE};
use crate::error::{ClientError, Result};

impl Client {
    /// A JSON control query; with `first`, returns after the first good reply.
    pub(super) async fn control<T: Message>(&self, key: &str, first: bool) -> Result<Vec<T>> {
        let replies = self
            .query(key, None, QueryTarget::All, self.inner.opts.timeout)
            .await?;
        let mut answers = Vec::new();
        let mut failure = None;
        let deadline = tokio::time::Instant::now() + self.inner.opts.timeout + TIMEOUT_GRACE;
        loop {
            let reply = match tokio::time::timeout_at(deadline, replies.recv_async()).await {
                Ok(Ok(reply)) => reply,
                // The query is complete (every queryable answered), or it is time.
                Ok(Err(_)) | Err(_) => break,
            };
            match self.decode_reply::<T>(key, reply, Codec::Json) {
                Ok(answer) => {
                    answers.push(answer);
                    if first {
                        break;
                    }
                }
                // zenoh's own timeout reply closes a query on which some replies came in.
                Err(ClientError::Timeout { .. }) if !answers.is_empty() => break,
                Err(err) => failure = Some(err),
            }
        }
        match (answers.is_empty(), failure) {
            (false, _) => Ok(answers),
            (true, Some(err)) => Err(err),
            (true, None) => Err(ClientError::NoReply {
                key: key.to_string(),
            }),
        }
    }

    /// Sends a query on `key` (with `payload` in its codec), replies handed over as they come.
    pub(super) async fn query(
        &self,
        key: &str,
        payload: Option<(ZBytes, Codec)>,
        target: QueryTarget,
        timeout: Duration,
    ) -> Result<FifoChannelHandler<Reply>> {
        let mut get = self
            .inner
            .session
            .get(key)
            .consolidation(ConsolidationMode::None)
            .target(target)
            .timeout(timeout);
        if let Some((payload, codec)) = payload {
            get = get
                .payload(payload)
                .encoding(Encoding::from(codec.encoding()));
        }
        get.await
            .map_err(|e| ClientError::zenoh(format!("sending a query on {key}"), e))
    }

    /// The first reply of a query that expects exactly one, waiting up to `timeout` (plus a
    /// grace for zenoh's own timeout reply).
    pub(super) async fn first_reply(
        &self,
        key: &str,
        replies: &FifoChannelHandler<Reply>,
        timeout: Duration,
    ) -> Result<Reply> {
        match tokio::time::timeout(timeout + TIMEOUT_GRACE, replies.recv_async()).await {
            Ok(Ok(reply)) => Ok(reply),
            Ok(Err(_)) => Err(ClientError::NoReply {
                key: key.to_string(),
            }),
            Err(_) => Err(ClientError::Timeout {
                key: key.to_string(),
                timeout,
            }),
        }
    }

    /// Decodes a reply as `T` (in its own encoding, else `fallback`), or its error.
    pub(super) fn decode_reply<T: Message>(
        &self,
        key: &str,
        reply: Reply,
        fallback: Codec,
    ) -> Result<T> {
        match reply.into_result() {
            Ok(sample) => {
                let codec =
                    Codec::from_encoding(&sample.encoding().to_string()).unwrap_or(fallback);
                codec
                    .decode::<T>(&sample.payload().to_bytes(), &self.inner.limits)
                    .map_err(|source| ClientError::Decode {
                        key: key.to_string(),
                        what: T::NAME,
                        source,
                    })
            }
            Err(err) => Err(self.reply_error(key, &err)),
        }
    }

    /// The typed error of an error reply: a neurosym `ErrorReply`, zenoh's own timeout, or
    /// something foreign.
    fn reply_error(&self, key: &str, err: &ReplyError) -> ClientError {
        let bytes = err.payload().to_bytes();
        match Codec::from_encoding(&err.encoding().to_string()) {
            Some(codec) => match codec.decode::<ErrorReply>(&bytes, &self.inner.limits) {
                Ok(reply) => ClientError::Server {
                    code: reply.code,
                    message: reply.message,
                    request_id: reply.request_id,
                },
                Err(source) => ClientError::Decode {
                    key: key.to_string(),
                    what: ErrorReply::NAME,
                    source,
                },
            },
            // zenoh answers a query that ran out of time with this `zenoh/string` error.
            None if bytes.as_ref() == b"Timeout" => ClientError::Timeout {
                key: key.to_string(),
                timeout: self.inner.opts.timeout,
            },
            None => ClientError::Foreign {
                key: key.to_string(),
                message: String::from_utf8_lossy(&bytes).into_owned(),
            },
        }
    }
}
