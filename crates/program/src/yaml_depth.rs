//! A guard before any YAML is parsed: how deeply its flow collections
//! (`[...]`, `{...}`) nest. The YAML scanner takes time quadratic in that
//! depth (100,000 `[` in a 200 KB file: 13 s, a node's params file hung over
//! 20 s), so every reader of a file (task, experiment, GP settings, primitive
//! set, a node's params) refuses one nested deeper than [`MAX_YAML_NESTING`]
//! before it parses a byte of it. Block nesting needs indentation, which a
//! file of at most `MAX_FILE_BYTES` cannot make deep.

/// The deepest flow nesting a YAML file may have; the suite's files nest under 10.
pub const MAX_YAML_NESTING: usize = 128;

/// The deepest `[`/`{` nesting of `text` outside quoted scalars and comments.
pub fn flow_nesting(text: &str) -> usize {
    let (mut depth, mut deepest) = (0usize, 0usize);
    let mut chars = text.chars().peekable();
    let mut after_space = true;
    while let Some(c) = chars.next() {
        match c {
            '[' | '{' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            ']' | '}' => depth = depth.saturating_sub(1),
            '"' => {
                // To the closing quote, past escapes.
                while let Some(d) = chars.next() {
                    match d {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        _ => {}
                    }
                }
            }
            '\'' => {
                // To the closing quote ('' is a quote inside).
                while let Some(d) = chars.next() {
                    if d == '\'' {
                        if chars.peek() == Some(&'\'') {
                            chars.next();
                        } else {
                            break;
                        }
                    }
                }
            }
            '#' if after_space => {
                for d in chars.by_ref() {
                    if d == '\n' {
                        break;
                    }
                }
            }
            _ => {}
        }
        after_space = c.is_whitespace() || c == '#';
    }
    deepest
}

/// Refuses `text` when its flow collections nest deeper than the limit:
/// the error says how deep and the limit.
pub fn check_yaml_nesting(text: &str) -> Result<(), String> {
    let depth = flow_nesting(text);
    if depth > MAX_YAML_NESTING {
        return Err(format!(
            "the YAML nests {depth} brackets deep; the limit is {MAX_YAML_NESTING} (no file of the suite needs 10)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nesting_is_counted_outside_strings_and_comments() {
        assert_eq!(flow_nesting("a: [1, {b: [2]}]\n"), 3);
        assert_eq!(flow_nesting("a: \"[[[[\" # [[[[[\nb: '[[''[' \n"), 0);
        assert_eq!(flow_nesting("a: [\"\\\"[\", 1]"), 1);
        assert_eq!(flow_nesting(&"[".repeat(100_000)), 100_000);
        let e = check_yaml_nesting(&format!("name: {}", "[".repeat(200))).unwrap_err();
        assert!(e.contains("200 brackets deep; the limit is 128"), "{e}");
        for file in ["tasks/tunnel.yaml", "tasks/filter.yaml", "experiments/chain-filter-to-sort.yaml"] {
            let text = std::fs::read_to_string(format!("{}/../../params/{file}", env!("CARGO_MANIFEST_DIR")))
                .unwrap();
            assert!(check_yaml_nesting(&text).is_ok(), "{file}");
        }
    }
}
