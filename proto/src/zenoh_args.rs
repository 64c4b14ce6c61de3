//! `ZenohArgs` (feature `zenoh`): the zenoh session flags of zenoh's own examples (`CommonArgs`),
//! flattened into the server and every online client subcommand, and their conversion into a
//! `zenoh::Config`. One definition, so every binary reads the same flags the same way.
//!
//! Without flags the session is a peer with multicast scouting on, so a server and a client on
//! one machine find each other with no configuration.
//! Deployments pass `-m client -e tcp/<router>:7447`, or a JSON5 file (`-c`, or `ZENOH_CONFIG`).

use std::path::PathBuf;

use thiserror::Error;

/// Zenoh session mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ZenohMode {
    /// Talks directly to other peers and routers; the default.
    Peer,
    /// Connects to one router (or peer) that routes for it.
    Client,
    /// Routes for others.
    Router,
}

impl ZenohMode {
    /// The mode's name in a zenoh configuration.
    pub fn as_str(self) -> &'static str {
        match self {
            ZenohMode::Peer => "peer",
            ZenohMode::Client => "client",
            ZenohMode::Router => "router",
        }
    }
}

/// The zenoh connection flags shared by `neurosym-server` and the `neurosym` subcommands.
#[derive(Debug, Clone, Default, PartialEq, Eq, clap::Args)]
pub struct ZenohArgs {
    /// A zenoh configuration file (JSON5); the other zenoh flags override it.
    #[arg(short, long, env = "ZENOH_CONFIG", value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The zenoh session mode [default: peer].
    #[arg(short, long, value_enum)]
    pub mode: Option<ZenohMode>,
    /// Endpoints to connect to, e.g. tcp/192.168.1.10:7447 (repeatable).
    #[arg(short = 'e', long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Endpoints to listen on, e.g. tcp/0.0.0.0:7447 (repeatable).
    #[arg(short, long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Disable the multicast-based scouting mechanism (then peers only meet through -e/-l).
    #[arg(long)]
    pub no_multicast_scouting: bool,
    /// Any other zenoh setting as KEY:VALUE, VALUE in JSON5, e.g.
    /// --cfg 'transport/unicast/max_links:2' (repeatable; applied last, in order).
    #[arg(long, value_name = "KEY:VALUE")]
    pub cfg: Vec<String>,
    /// File whose content (less a trailing newline) is the zenoh user/password password
    /// (transport/auth/usrpwd/password), e.g. a compose or Kubernetes secret, so that it is
    /// neither on the command line (where `ps` shows it) nor in the configuration file.
    #[arg(long, env = "NEUROSYM_ZENOH_PASSWORD_FILE", value_name = "FILE")]
    pub password_file: Option<PathBuf>,
    /// The same password from the environment (NEUROSYM_ZENOH_PASSWORD); prefer it or
    /// --password-file to --cfg, which puts it on the command line.
    #[arg(
        long,
        env = "NEUROSYM_ZENOH_PASSWORD",
        hide_env_values = true,
        value_name = "PASSWORD"
    )]
    pub password: Option<String>,
}

/// A zenoh configuration that could not be built.
#[derive(Debug, Error)]
pub enum ZenohConfigError {
    /// The configuration file could not be read or parsed.
    #[error("zenoh configuration file {}: {reason}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// Zenoh's reason.
        reason: String,
    },
    /// The password file could not be read.
    #[error("zenoh password file {}: {reason}", path.display())]
    PasswordFile {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A `--cfg` item has no `:`.
    #[error("--cfg {item:?} is not KEY:VALUE")]
    NotKeyValue {
        /// The item.
        item: String,
    },
    /// Zenoh refused a setting.
    #[error("zenoh setting {key} = {value}: {reason}")]
    Setting {
        /// The key, e.g. `mode`.
        key: String,
        /// The JSON5 value.
        value: String,
        /// Zenoh's reason.
        reason: String,
    },
}

impl ZenohArgs {
    /// Whether the flags say where to connect: a configuration file (`-c` / `ZENOH_CONFIG`) or
    /// at least one `-e` endpoint.
    pub fn names_a_peer(&self) -> bool {
        self.config.is_some() || !self.connect.is_empty()
    }

    /// These flags, or, when they name no peer ([`ZenohArgs::names_a_peer`]), a session that
    /// only reaches `endpoint` on this machine: a connection to it with multicast and gossip
    /// scouting off (other flags still apply on top). The load tester's default.
    pub fn or_only(&self, endpoint: &str) -> ZenohArgs {
        if self.names_a_peer() {
            return self.clone();
        }
        let mut args = self.clone();
        args.connect = vec![endpoint.to_string()];
        args.no_multicast_scouting = true;
        // First, so that a user's own --cfg can still turn gossip back on.
        args.cfg.insert(0, "scouting/gossip/enabled:false".into());
        args
    }
}

fn insert(config: &mut zenoh::Config, key: &str, value: String) -> Result<(), ZenohConfigError> {
    config
        .insert_json5(key, &value)
        .map_err(|e| ZenohConfigError::Setting {
            key: key.to_string(),
            reason: e.to_string(),
            value,
        })
}

fn json_list(items: &[String]) -> String {
    serde_json::Value::from(items.to_vec()).to_string()
}

impl TryFrom<&ZenohArgs> for zenoh::Config {
    type Error = ZenohConfigError;

    fn try_from(args: &ZenohArgs) -> Result<Self, Self::Error> {
        let mut config = match &args.config {
            Some(path) => zenoh::Config::from_file(path).map_err(|e| ZenohConfigError::File {
                path: path.clone(),
                reason: e.to_string(),
            })?,
            None => zenoh::Config::default(),
        };
        if let Some(mode) = args.mode {
            insert(
                &mut config,
                "mode",
                serde_json::Value::from(mode.as_str()).to_string(),
            )?;
        }
        if !args.connect.is_empty() {
            insert(&mut config, "connect/endpoints", json_list(&args.connect))?;
        }
        if !args.listen.is_empty() {
            insert(&mut config, "listen/endpoints", json_list(&args.listen))?;
        }
        if args.no_multicast_scouting {
            insert(&mut config, "scouting/multicast/enabled", "false".into())?;
        }
        let password = match &args.password_file {
            Some(path) => Some(
                std::fs::read_to_string(path)
                    .map_err(|e| ZenohConfigError::PasswordFile {
                        path: path.clone(),
                        reason: e.to_string(),
                    })?
                    .trim_end_matches(['\r', '\n'])
                    .to_string(),
            ),
            None => args.password.clone(),
        };
        if let Some(password) = password {
            let value = serde_json::Value::from(password).to_string();
            insert(&mut config, "transport/auth/usrpwd/password", value)?;
        }
        for item in &args.cfg {
            let (key, value) = item
                .split_once(':')
                .ok_or_else(|| ZenohConfigError::NotKeyValue { item: item.clone() })?;
            insert(&mut config, key, value.to_string())?;
        }
        Ok(config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_become_settings() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let args = ZenohArgs {
            mode: Some(ZenohMode::Client),
            connect: vec!["tcp/127.0.0.1:7447".into()],
            no_multicast_scouting: true,
            cfg: vec!["scouting/gossip/enabled:false".into()],
            ..ZenohArgs::default()
        };
        let config = zenoh::Config::try_from(&args)?;
        assert_eq!(config.get_json("mode")?, "\"client\"");
        assert!(
            config
                .get_json("connect/endpoints")?
                .contains("tcp/127.0.0.1:7447")
        );
        assert_eq!(config.get_json("scouting/multicast/enabled")?, "false");
        assert_eq!(config.get_json("scouting/gossip/enabled")?, "false");
        let bad = ZenohArgs {
            cfg: vec!["no-colon".into()],
            ..ZenohArgs::default()
        };
        assert!(matches!(
            zenoh::Config::try_from(&bad),
            Err(ZenohConfigError::NotKeyValue { .. })
        ));
        Ok(())
    }

    #[test]
    fn the_password_comes_from_its_file() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        // No tempfile in this crate's dev-dependencies: a file named after the process.
        let path = std::env::temp_dir().join(format!("neurosym-password-{}", std::process::id()));
        std::fs::write(&path, "s3cret\n")?;
        let args = ZenohArgs {
            password_file: Some(path.clone()),
            password: Some("ignored: the file wins".into()),
            ..ZenohArgs::default()
        };
        let config = zenoh::Config::try_from(&args);
        std::fs::remove_file(&path)?;
        let set = config?.get_json("transport/auth/usrpwd/password")?;
        assert!(set.contains("s3cret") || set.contains('*'), "{set}");
        let missing = ZenohArgs {
            password_file: Some(path),
            ..ZenohArgs::default()
        };
        assert!(matches!(
            zenoh::Config::try_from(&missing),
            Err(ZenohConfigError::PasswordFile { .. })
        ));
        Ok(())
    }

    #[test]
    fn or_only_applies_when_no_peer_is_named()
    -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let bare = ZenohArgs {
            cfg: vec!["scouting/gossip/enabled:true".into()],
            ..ZenohArgs::default()
        };
        let only = bare.or_only("tcp/127.0.0.1:7447");
        assert_eq!(only.connect, vec!["tcp/127.0.0.1:7447".to_string()]);
        assert!(only.no_multicast_scouting);
        // The user's own --cfg comes after the default, so it wins.
        let config = zenoh::Config::try_from(&only)?;
        assert_eq!(config.get_json("scouting/gossip/enabled")?, "true");
        let named = ZenohArgs {
            connect: vec!["tcp/127.0.0.1:9000".into()],
            ..ZenohArgs::default()
        };
        assert_eq!(named.or_only("tcp/127.0.0.1:7447"), named);
        Ok(())
    }
}
