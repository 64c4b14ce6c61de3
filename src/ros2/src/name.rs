//! ROS names: a topic resolved against the node's namespace into its fully qualified name.

/// Why a name is not a ROS name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "`{0}` is not a ROS name (tokens of letters, digits and `_`, not starting with a digit, \
     separated by single `/`; `~` and substitutions are not supported)"
)]
pub struct BadName(pub String);

/// `name` resolved in `namespace` (absolute names stay as they are): `/ns/name`, no trailing `/`.
pub fn resolve(namespace: &str, name: &str) -> Result<String, BadName> {
    let full = if name.starts_with('/') {
        name.to_string()
    } else {
        format!("{}/{name}", namespace.trim_end_matches('/'))
    };
    let bad = || BadName(name.to_string());
    if !full.starts_with('/') {
        return Err(bad());
    }
    let tokens: Vec<&str> = full[1..].split('/').collect();
    if !tokens.iter().all(|t| valid_token(t)) {
        return Err(bad());
    }
    Ok(full)
}

/// Checks a namespace: `/` or an absolute name.
pub fn namespace(ns: &str) -> Result<String, BadName> {
    if ns == "/" {
        return Ok(ns.to_string());
    }
    resolve("/", ns).map_err(|_| BadName(ns.to_string()))
}

/// A node name: one token.
pub fn node_name(name: &str) -> Result<String, BadName> {
    if valid_token(name) {
        Ok(name.to_string())
    } else {
        Err(BadName(name.to_string()))
    }
}

fn valid_token(t: &str) -> bool {
    !t.is_empty()
        && !t.starts_with(|c: char| c.is_ascii_digit())
        && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use super::*;

    #[test]
    fn names_resolve_in_their_namespace() {
        assert_eq!(resolve("/", "people").unwrap(), "/people");
        assert_eq!(resolve("/robot1", "people").unwrap(), "/robot1/people");
        assert_eq!(resolve("/robot1/", "people").unwrap(), "/robot1/people");
        assert_eq!(resolve("/robot1", "/people").unwrap(), "/people");
        assert_eq!(
            resolve("/", "/perception/object_recognition/tracking/objects").unwrap(),
            "/perception/object_recognition/tracking/objects"
        );
    }

    #[test]
    fn bad_names_are_refused() {
        for bad in ["", "/", "a//b", "~/x", "1abc", "a b", "x/", "a/{node}"] {
            assert!(resolve("/", bad).is_err(), "{bad}");
        }
        assert!(namespace("robot").is_ok());
        assert!(namespace("/robot 1").is_err());
        assert!(node_name("a/b").is_err());
    }
}
