//! [`declare!`](crate::declare): a settings struct's fields declared once, beside the struct.
//!
//! One table per struct gives, for each field, its kind, unit and meaning; the macro writes
//! the struct's `params()` (the declarations, defaults taken from the struct's `Default`) and
//! `from_resolved()` (the values read back). Each dotted path exists once, as
//! `prefix.field`, built by the macro for both, so the declaration and the reading cannot
//! drift apart.

use crate::{Default as D, Resolved};

/// `prefix.field`, or `field` at the top level.
pub fn join(prefix: &str, field: &str) -> String {
    if prefix.is_empty() {
        field.to_string()
    } else {
        // (Not `format!`: a sweep builds every point's scenario through these paths, and
        // the formatting machinery cost ten times the copies.)
        let mut s = String::with_capacity(prefix.len() + 1 + field.len());
        s.push_str(prefix);
        s.push('.');
        s.push_str(field);
        s
    }
}

/// A field type a declaration can hold.
pub trait FieldValue: Sized {
    /// The declaration's default for this value.
    fn declared(&self) -> D;
    /// Read the validated value at `path`.
    fn read(r: &Resolved, path: &str) -> Self;
}

impl FieldValue for f64 {
    fn declared(&self) -> D {
        D::Float(*self)
    }
    fn read(r: &Resolved, path: &str) -> f64 {
        r.f64(path)
    }
}

impl FieldValue for Option<f64> {
    /// `None`: the field is unset unless given.
    fn declared(&self) -> D {
        match self {
            Some(x) => D::Float(*x),
            None => D::Unset,
        }
    }
    fn read(r: &Resolved, path: &str) -> Option<f64> {
        r.opt_f64(path)
    }
}

impl FieldValue for u32 {
    fn declared(&self) -> D {
        D::Int(i64::from(*self))
    }
    fn read(r: &Resolved, path: &str) -> u32 {
        u32::try_from(r.int(path)).expect("range checked by the schema")
    }
}

/// A field whose value is one of a fixed list of names (declared `Kind::Choice(T::NAMES)`).
pub trait Choice: Copy + 'static {
    /// Every name, as files spell them.
    const NAMES: &'static [&'static str];
    fn name(self) -> &'static str;
    fn parse(s: &str) -> Option<Self>;
}

impl<T: Choice> FieldValue for T {
    fn declared(&self) -> D {
        D::Text(self.name())
    }
    fn read(r: &Resolved, path: &str) -> T {
        T::parse(r.text(path)).expect("choice checked by the schema")
    }
}

impl FieldValue for bool {
    fn declared(&self) -> D {
        D::Bool(*self)
    }
    fn read(r: &Resolved, path: &str) -> bool {
        r.bool(path)
    }
}

/// Declare the settable fields of a struct that implements `Default`:
///
/// ```
/// #[derive(Default)]
/// struct Filter { tau_s: f64, enabled: bool }
///
/// gfmswing_params::declare! {
///     Filter in "filter" {
///         tau_s: gfmswing_params::Kind::positive(10.0), "s", "time constant";
///         enabled: gfmswing_params::Kind::Bool, "-", "filter in service";
///     }
/// }
///
/// let params = Filter::params();
/// assert_eq!(params[0].path, "filter.tau_s");
/// let mut schema = gfmswing_params::Schema::new();
/// schema.extend(params);
/// let r = gfmswing_params::Resolved::from_toml(&schema, "f.toml", "[filter]\ntau_s = 2\n").unwrap();
/// let f = Filter::from_resolved(&r);
/// assert_eq!((f.tau_s, f.enabled), (2.0, false));
/// ```
///
/// A field whose path differs from its name is written `field = "path_name": …`.
///
/// `Struct at { … }` declares a struct used under several prefixes with different defaults
/// (the relay's zones and blinders): it writes `declare_at(prefix, &defaults)` and
/// `read_at(r, prefix, base)`, which fills the declared fields and takes the others from
/// `base`.
#[macro_export]
macro_rules! declare {
    (
        $ty:ident at {
            $( $field:ident $(= $name:literal)? : $kind:expr, $unit:literal, $doc:literal; )*
        }
    ) => {
        impl $ty {
            /// The declarations of this struct's fields under `prefix`, defaults from `d`.
            pub fn declare_at(prefix: &str, d: &Self) -> ::std::vec::Vec<$crate::Param> {
                ::std::vec![ $(
                    $crate::Param::new(
                        $crate::declare::join(prefix, $crate::declare!(@name $field $(, $name)?)),
                        $kind,
                        $crate::FieldValue::declared(&d.$field),
                        $unit,
                        $doc,
                    ),
                )* ]
            }

            /// The declared fields' values under `prefix`; the other fields from `base`.
            #[allow(clippy::needless_update)]
            pub fn read_at(r: &$crate::Resolved, prefix: &str, base: Self) -> Self {
                Self {
                    $( $field: $crate::FieldValue::read(
                        r,
                        &$crate::declare::join(prefix, $crate::declare!(@name $field $(, $name)?)),
                    ), )*
                    ..base
                }
            }
        }
    };
    (
        $ty:ident in $prefix:literal {
            $( $field:ident $(= $name:literal)? : $kind:expr, $unit:literal, $doc:literal; )*
        }
    ) => {
        impl $ty {
            /// The declarations of this struct's fields (defaults from `Default`).
            pub fn params() -> ::std::vec::Vec<$crate::Param> {
                let d = <$ty as ::core::default::Default>::default();
                ::std::vec![ $(
                    $crate::Param::new(
                        $crate::declare!(@path $prefix, $field $(, $name)?),
                        $kind,
                        $crate::FieldValue::declared(&d.$field),
                        $unit,
                        $doc,
                    ),
                )* ]
            }

            /// The fields' values from a resolved file (validated against [`Self::params`]).
            pub fn from_resolved(r: &$crate::Resolved) -> Self {
                Self { $(
                    $field: $crate::FieldValue::read(
                        r,
                        $crate::declare!(@path $prefix, $field $(, $name)?),
                    ),
                )* }
            }
        }
    };
    (@name $field:ident) => { stringify!($field) };
    (@name $field:ident, $name:literal) => { $name };
    (@path $prefix:literal, $field:ident) => { concat!($prefix, ".", stringify!($field)) };
    (@path $prefix:literal, $field:ident, $name:literal) => { concat!($prefix, ".", $name) };
}
