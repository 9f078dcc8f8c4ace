//! Parameter metadata declared once, and the validating TOML reader built on it.
//!
//! Every user-settable field of gfmswing (system, controls, limiter, relay, solver, …) is a
//! [`Param`]: a dotted path, a kind with its allowed range, a default, a unit and a one-line
//! meaning. A [`Schema`] is a list of them plus the arrays of tables (events). The same schema
//! drives three things, so they can never disagree:
//!
//! * reading a TOML file: unknown keys are rejected, missing keys take the default, every value
//!   is type- and range-checked, and errors name the file, line, field and allowed range;
//! * command-line overrides (`--set dotted.path=value`), checked the same way;
//! * the generated reference page (`docs/scenario-reference.md`).
//!
//! This crate knows nothing about power systems; `model` and `relay` declare their fields here
//! so that both (and `relay` without depending on `model`) share one mechanism.

#[doc(hidden)]
pub mod declare;
mod error;
mod read;
mod resolve;
mod schema;

pub use declare::{Choice, FieldValue};
pub use error::{ConfigError, Origin};
pub use read::{read_limited, read_text_limited, DATA_LIMIT, TEXT_LIMIT};
pub use resolve::{parse_override, RawValue, Resolved, Value};
pub use schema::{ArraySpec, Default, Kind, Param, Schema, Variant};
