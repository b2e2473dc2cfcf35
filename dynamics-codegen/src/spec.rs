//! What both generators (`generate.rs`, `generate_derivatives.rs`) describe a generated
//! function with: its arguments, return type, the outputs it builds in a fresh expression graph
//! and how they become its value; and the inputs and vector constructors they share.

use crate::expr::Expr;
use crate::model::Model;
use proc_macro2::TokenStream;
use quote::quote;

pub(crate) fn inputs(model: &Model, arg: &str) -> Vec<Expr> {
    let prefix = if arg == "q" {
        "q".to_string()
    } else {
        arg.to_string()
    };
    model
        .joint_names
        .iter()
        .enumerate()
        .map(|(i, j)| Expr::input(&format!("{arg}[{i}]"), &format!("{prefix}_{j}")))
        .collect()
}

/// Turns the rendered outputs (with their structural-zero flags) into a function's tail.
pub(crate) type Finish = Box<dyn Fn(&[TokenStream], &[bool]) -> TokenStream>;

/// A generated function: its arguments, its return type and how its outputs become the value.
pub(crate) struct FnSpec {
    pub name: std::borrow::Cow<'static, str>,
    pub doc: String,
    pub args: Vec<(&'static str, TokenStream)>,
    pub ret: TokenStream,
    /// Builds the outputs inside a fresh graph.
    pub build: Box<dyn Fn() -> Vec<Expr>>,
    pub finish: Finish,
}

pub(crate) fn vector_ctor(len: TokenStream, outs: &[TokenStream]) -> TokenStream {
    quote! { nalgebra::SVector::<f64, #len>::from([#(#outs),*]) }
}
