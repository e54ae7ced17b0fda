//! Rules that the checker and a backend both apply, defined once so that a script's lint and
//! the run's own check agree: the bar-fit tolerance (`imp::bar-misfit` and the simulator's
//! `imp::sim::bar-misfit`) and the ROS 2 name rules (`imp::bad-bridge` and the bridge's
//! enclave lookup).
//!
//! It names no type of any stage, so `check` and `backends` can both depend on it without
//! either naming the other (a backend naming a lint module would tie the robot to the checker,
//! and the checker must build without the backends' features).

/// How far (m) the hands may be from a bar's length when it bolts before a warning.
pub const BAR_FIT_TOLERANCE: f64 = 0.02;

/// Why `name` is not an SROS2 enclave path (`/`-separated tokens of letters, digits and `_`,
/// starting with `/`, none starting with a digit), `None` if it is.
pub fn enclave_problem(name: &str) -> Option<&'static str> {
    let Some(rest) = name.strip_prefix('/') else {
        return Some("it must start with `/`");
    };
    if rest.is_empty() {
        return Some("the root `/` is the keystore's enclaves folder itself, not an enclave");
    }
    for token in rest.split('/') {
        if token.is_empty() {
            return Some("it has an empty token (`//` or a trailing `/`)");
        }
        if !token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Some("its tokens may hold only letters, digits and `_`");
        }
        if token.starts_with(|c: char| c.is_ascii_digit()) {
            return Some("a token may not start with a digit");
        }
    }
    None
}

/// Why `name` is not a valid fully qualified or relative ROS 2 topic name, `None` if it is
/// (the rules of `rcl_validate_topic_name`, without `~` and `{}` substitutions).
pub fn topic_problem(name: &str) -> Option<&'static str> {
    if name.is_empty() {
        return Some("it is empty");
    }
    if name.ends_with('/') {
        return Some("it ends with `/`");
    }
    if name.contains("//") {
        return Some("it contains `//`");
    }
    if name.contains("__") {
        return Some("it contains `__`");
    }
    for token in name.trim_start_matches('/').split('/') {
        let Some(c) = token.chars().next() else {
            return Some("it has an empty token");
        };
        if c.is_ascii_digit() {
            return Some("a token starts with a digit");
        }
        if !token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Some("it has a character other than letters, digits, `_` and `/`");
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::{enclave_problem, topic_problem};

    #[test]
    fn topic_names() {
        for ok in [
            "/joint_states",
            "joint_states",
            "/lbr/effort_controller/commands",
            "/a1/b_2",
        ] {
            assert_eq!(topic_problem(ok), None, "{ok}");
        }
        for bad in [
            "", "/", "/a/", "//a", "/a b", "/1a", "/a/9", "/a__b", "/a-b", "/ä",
        ] {
            assert!(topic_problem(bad).is_some(), "{bad}");
        }
    }

    #[test]
    fn enclave_names() {
        assert_eq!(enclave_problem("/imp"), None);
        assert_eq!(enclave_problem("/robots/panda_1"), None);
        assert!(enclave_problem("imp").is_some());
        assert!(enclave_problem("/").is_some());
        assert!(enclave_problem("/a//b").is_some());
        assert!(enclave_problem("/a/").is_some());
        assert!(enclave_problem("/../etc").is_some());
        assert!(enclave_problem("/1a").is_some());
    }
}
