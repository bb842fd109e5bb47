//! Topic patterns, as `record --topic`, `replay --topic` and `echo` take them.

/// Whether `topic` matches `pattern`, where `*` matches any run of characters.
pub fn topic_matches(pattern: &str, topic: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == topic,
        Some((head, rest)) => {
            let Some(tail) = topic.strip_prefix(head) else {
                return false;
            };
            (0..=tail.len()).any(|i| tail.is_char_boundary(i) && topic_matches(rest, &tail[i..]))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_patterns() {
        assert!(topic_matches("*", "rov/state"));
        assert!(topic_matches("rov/*", "rov/state"));
        assert!(topic_matches("*/state", "rov/state"));
        assert!(!topic_matches("sim/*", "rov/state"));
        assert!(topic_matches("rov/state", "rov/state"));
        assert!(!topic_matches("rov/stat", "rov/state"));
    }
}
