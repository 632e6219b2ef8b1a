//! Input and output of a run: frame sources ([`input`]), the files a detect run writes
//! ([`output`]) and the operator overlay image ([`overlay`](mod@overlay)). Nothing here knows the method;
//! it moves frames in and results out.

pub mod input;
pub mod output;
pub mod overlay;

pub use input::{Input, InputFrame, Source};
pub use output::{OutputDir, Save};
pub use overlay::overlay;
