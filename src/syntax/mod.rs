//! Parsing: `.imp` text to a typed AST whose nodes carry spans. Parsing never fails; errors become diagnostics.
