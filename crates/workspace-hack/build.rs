//! Present so that cargo counts the crate's build-dependencies (they unify
//! the features of build scripts' and proc macros' dependencies too).
fn main() {}
