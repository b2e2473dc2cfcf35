//! Names that become Rust identifiers in the generated module.
//!
//! The mapping (docs/model-format.md): the model's `name` (or the module name given to the
//! builder) is the module's identifier as written; each joint and contact name, upper-cased, is a
//! constant in `joint::` / `contact::`. Link names only appear in strings, but follow the same
//! rule so that a model reads the same everywhere. `proc_macro2::Ident::new` panics on a name
//! that is not an identifier and accepts keywords (which then fail to parse), so every name is
//! checked here, before generation.

/// Strict, reserved and edition-2024 keywords: none may be a module name.
const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield", "union",
];

/// Why `name` cannot be a Rust identifier, or `None` when it can.
pub fn problem(name: &str) -> Option<String> {
    let first = name.chars().next();
    if name.is_empty() {
        return Some("a name must not be empty".into());
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
    {
        return Some(format!(
            "`{}` is not a valid identifier: {c:?} is not a letter, digit or `_`",
            name.escape_debug()
        ));
    }
    if first.is_some_and(|c| c.is_ascii_digit()) {
        return Some(format!(
            "`{name}` is not a valid identifier: it starts with a digit (Rust names start with a letter or `_`)"
        ));
    }
    if name == "_" {
        return Some("`_` alone is not a name".into());
    }
    if KEYWORDS.contains(&name) {
        return Some(format!(
            "`{name}` is a Rust keyword and cannot name a module"
        ));
    }
    None
}

/// Finds two names that become the same constant once upper-cased (`foot` and `Foot`).
pub fn upper_case_clash(names: &[&str]) -> Option<(usize, usize)> {
    let upper: Vec<String> = names.iter().map(|n| n.to_uppercase()).collect();
    (0..names.len()).find_map(|j| (0..j).find(|&i| upper[i] == upper[j]).map(|i| (i, j)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_what_quote_cannot_make() {
        for bad in [
            "", "1_000", "1E309", "0x7fff", "a-b", "é", "_", "fn", "type", "a b",
        ] {
            assert!(problem(bad).is_some(), "{bad:?} accepted");
        }
        for good in ["a", "_a", "stance_foot", "L2", "SELF", "x"] {
            assert!(problem(good).is_none(), "{good:?} rejected");
            // what quote makes of an accepted name (it panics on a number)
            let _ = proc_macro2::Ident::new(good, proc_macro2::Span::call_site());
        }
    }

    #[test]
    fn finds_upper_case_clashes() {
        assert_eq!(upper_case_clash(&["foot", "knee", "Foot"]), Some((0, 2)));
        assert_eq!(upper_case_clash(&["foot", "knee"]), None);
    }
}
