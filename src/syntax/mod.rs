//! Text → AST: the pest grammar in `grammar/imp.pest`, the recovering parser and the typed syntax tree.

pub mod ast;
pub mod names;
pub mod parse;
pub mod words;

pub use ast::Ast;
pub use parse::{parse, parse_expr};
