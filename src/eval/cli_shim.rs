//! removed when main.rs uses cli::eval and cli::train: the command line's modules (`src/cli/`),
//! compiled into the library so that main.rs keeps compiling unchanged until it declares them.

pub mod eval {
    use crate as fontcomplete;
    include!("../cli/eval.rs");
}

pub mod train {
    use crate as fontcomplete;
    include!("../cli/train.rs");
}
