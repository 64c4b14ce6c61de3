//! `ConfigError`: why a service configuration was refused (unreadable, unparsable, or a value
//! out of its domain, naming the key).

use std::path::PathBuf;

/// A configuration that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// The file is not valid TOML for [`ServeConfig`](crate::config::ServeConfig).
    #[error("{}: {source}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The reason, with line and column.
        source: Box<toml::de::Error>,
    },
    /// A value is out of its domain.
    #[error("invalid setting {key} = {value}: {reason}")]
    Invalid {
        /// The setting.
        key: &'static str,
        /// Its value.
        value: String,
        /// What it must be.
        reason: &'static str,
    },
}

impl ConfigError {
    /// The setting `key` = `value` is out of its domain: it `reason`.
    pub fn invalid(key: &'static str, value: impl ToString, reason: &'static str) -> Self {
        ConfigError::Invalid {
            key,
            value: value.to_string(),
            reason,
        }
    }

    /// `Ok` when `ok`, else [`ConfigError::invalid`].
    pub fn check(
        ok: bool,
        key: &'static str,
        value: impl ToString,
        reason: &'static str,
    ) -> Result<(), Self> {
        if ok {
            Ok(())
        } else {
            Err(Self::invalid(key, value, reason))
        }
    }

    /// [`ConfigError::check`] that `value` is at least 1.
    pub fn at_least_one<T: PartialOrd + From<u8> + ToString>(
        key: &'static str,
        value: T,
    ) -> Result<(), Self> {
        let ok = value >= T::from(1);
        Self::check(ok, key, value, "must be at least 1")
    }

    /// [`ConfigError::check`] that `value` is a finite number > 0.
    pub fn positive(key: &'static str, value: f64) -> Result<(), Self> {
        let ok = value.is_finite() && value > 0.0;
        Self::check(ok, key, value, "must be a finite number > 0")
    }

    /// [`ConfigError::check`] that `value` is a finite number >= 0.
    pub fn non_negative(key: &'static str, value: f64) -> Result<(), Self> {
        let ok = value.is_finite() && value >= 0.0;
        Self::check(ok, key, value, "must be a finite number >= 0")
    }
}
