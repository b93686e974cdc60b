//! Where the master is and who we are to it.

use crate::LinkError;

/// The master `roscore` starts when `ROS_MASTER_URI` is not set.
pub const DEFAULT_MASTER_URI: &str = "http://localhost:11311";

/// A link's master, ROS node name and topic.
#[derive(Debug, Clone)]
pub struct Config {
    /// `http://HOST:PORT` of the ROS master.
    pub master_uri: String,
    /// The global ROS node name (`/gazeflow_ros1_bridge`).
    pub node_name: String,
    /// The global topic name (`/nav`).
    pub topic: String,
}

impl Config {
    /// Checks and resolves the three like ROS does: an empty master URI means
    /// `ROS_MASTER_URI`, then [`DEFAULT_MASTER_URI`]; names become global; a gazeflow node id's
    /// dashes become underscores (ROS names allow letters, digits, `_` and `/`).
    pub fn new(master_uri: &str, node_name: &str, topic: &str) -> Result<Self, LinkError> {
        let master_uri = if master_uri.trim().is_empty() {
            std::env::var("ROS_MASTER_URI").unwrap_or_else(|_| DEFAULT_MASTER_URI.into())
        } else {
            master_uri.trim().to_string()
        };
        if !master_uri.starts_with("http://") || master_uri.len() <= "http://".len() {
            return Err(LinkError::Config(format!(
                "master URI `{master_uri}` is not of the form http://HOST:PORT"
            )));
        }
        let node_name = global(&node_name.replace('-', "_"), "node name")?;
        let topic = global(topic, "topic")?;
        Ok(Self {
            master_uri,
            node_name,
            topic,
        })
    }
}

/// `name` as a global ROS name, or why it is not one.
fn global(name: &str, what: &str) -> Result<String, LinkError> {
    let name = name.trim();
    let bare = name.trim_start_matches('/');
    let valid = bare.split('/').all(|part| {
        part.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    });
    if bare.is_empty() || !valid {
        return Err(LinkError::Config(format!(
            "ROS {what} `{name}` is not a valid ROS name (letters, digits, `_`, separated by `/`, \
             each part starting with a letter)"
        )));
    }
    Ok(format!("/{bare}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_global_and_bad_ones_are_named() {
        let c = Config::new("http://10.0.0.2:11311", "gazeflow-ros1-bridge", "nav").expect("valid");
        assert_eq!(c.node_name, "/gazeflow_ros1_bridge");
        assert_eq!(c.topic, "/nav");
        let c =
            Config::new(" http://car:11311 ", "n", "/vesc/high_level/input/nav_0").expect("valid");
        assert_eq!(c.master_uri, "http://car:11311");
        assert_eq!(c.topic, "/vesc/high_level/input/nav_0");
        for bad in ["", "/", "2fast", "a b", "cam//image", "ümlaut"] {
            let e = Config::new("http://car:11311", "n", bad).expect_err(bad);
            assert!(e.to_string().contains("topic"), "{e}");
        }
        let e = Config::new("car:11311", "n", "/nav").expect_err("no scheme");
        assert!(e.to_string().contains("car:11311"), "{e}");
    }
}
