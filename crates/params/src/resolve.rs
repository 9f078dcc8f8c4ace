use std::collections::BTreeMap;
use std::sync::Arc;

use serde_json::{json, Map as JsonMap, Value as Json};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use crate::error::{ConfigError, Origin};
use crate::schema::{ArraySpec, Default, Kind, Param, Schema};

/// A checked value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Float(f64),
    Int(i64),
    Bool(bool),
    Text(String),
    /// A [`Kind::List`]: scalar elements, each with its own position in the file, checked
    /// later against whatever field they are meant for.
    List(Vec<(RawValue, Origin)>),
}

impl Value {
    fn to_json(&self) -> Json {
        match self {
            Value::Float(x) => json!(x),
            Value::Int(x) => json!(x),
            Value::Bool(x) => json!(x),
            Value::Text(x) => json!(x),
            Value::List(items) => Json::Array(items.iter().map(|(r, _)| r.to_json()).collect()),
        }
    }
    /// The value as a TOML file writes it (`0.25`, `"variable"`, `true`; a list as its size).
    pub fn describe(&self) -> String {
        match self {
            Value::Float(x) => format!("{x}"),
            Value::Int(x) => format!("{x}"),
            Value::Bool(x) => format!("{x}"),
            Value::Text(x) => format!("\"{x}\""),
            Value::List(items) => format!("a list of {} values", items.len()),
        }
    }
}

/// The values of a file by dotted path (the paths shared: a sweep clones them for every
/// point).
type Given = BTreeMap<Arc<str>, (Value, Origin)>;

/// A settings file after validation: every declared field has a value (given or default),
/// with the place it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub file: String,
    values: Given,
    arrays: BTreeMap<String, Vec<Resolved>>,
    /// The schema's fields (shared: a sweep clones a resolved base for every point).
    params: Arc<[Param]>,
    /// The arrays' declarations (to re-check an element whose kind an override changes).
    specs: Arc<[ArraySpec]>,
}

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    fn origin(&self, span: std::ops::Range<usize>) -> Origin {
        let (line, col) = line_col(self.text, span.start);
        Origin::File {
            file: self.file.into(),
            line,
            col,
        }
    }
}

/// 1-based line and column of a byte offset.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|s| s.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

impl Resolved {
    /// Parse `text` (the contents of `file`) against `schema`.
    pub fn from_toml(schema: &Schema, file: &str, text: &str) -> Result<Resolved, ConfigError> {
        let table = DeTable::parse(text).map_err(|e| {
            let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
            let mut message = e.message().to_string();
            // The parser says only "duplicate key"; name it (its span is the key).
            if message.contains("duplicate key") {
                if let Some(key) = e.span().and_then(|s| text.get(s)) {
                    message = format!("duplicate key `{}`", key.trim());
                }
            }
            ConfigError::Syntax {
                file: file.to_string(),
                line,
                col,
                message,
            }
        })?;
        let ctx = Ctx { file, text };
        let mut given = BTreeMap::new();
        let mut arrays = BTreeMap::new();
        walk(
            &ctx,
            schema,
            &schema.params,
            "",
            table.get_ref(),
            &mut given,
            &mut arrays,
        )?;
        let mut r = Self::complete(file, &schema.params, given, arrays)?;
        r.specs = schema.arrays.as_slice().into();
        Ok(r)
    }

    /// All defaults (no file).
    pub fn defaults(schema: &Schema, label: &str) -> Result<Resolved, ConfigError> {
        Self::from_toml(schema, label, "")
    }

    fn complete(
        file: &str,
        params: &[Param],
        given: Given,
        arrays: BTreeMap<String, Vec<Resolved>>,
    ) -> Result<Resolved, ConfigError> {
        Self::fill(file, params, given, arrays, true)
    }

    /// `given` with the defaults of the fields not given; a missing required field is an
    /// error when `strict` (else it stays absent, for [`Resolved::check_complete`]).
    fn fill(
        file: &str,
        params: &[Param],
        mut given: Given,
        arrays: BTreeMap<String, Vec<Resolved>>,
        strict: bool,
    ) -> Result<Resolved, ConfigError> {
        for p in params {
            if given.contains_key(p.path.as_str()) {
                continue;
            }
            let v = match &p.default {
                Default::Float(x) => Value::Float(*x),
                Default::Int(x) => Value::Int(*x),
                Default::Bool(x) => Value::Bool(*x),
                Default::Text(s) => Value::Text((*s).to_string()),
                Default::Unset => continue,
                Default::Required if !strict => continue,
                Default::Required => {
                    return Err(ConfigError::Missing {
                        file: file.to_string(),
                        field: p.path.clone(),
                        meaning: format!("{}; allowed: {}", p.doc, p.kind.allowed(p.unit)),
                    })
                }
            };
            given.insert(
                p.path.as_str().into(),
                (v, Origin::Default { file: file.into() }),
            );
        }
        Ok(Resolved {
            file: file.to_string(),
            values: given,
            arrays,
            params: params.into(),
            specs: Arc::new([]),
        })
    }

    /// Every required field of every array element has a value. Changing an element's
    /// kind (`--set events.0.kind=fault`) may leave the new kind's required fields unset
    /// until later overrides give them; this names the first still missing, with its
    /// index (`events.0.duration_s`) and allowed range.
    pub fn check_complete(&self) -> Result<(), ConfigError> {
        for (apath, elems) in &self.arrays {
            for (i, elem) in elems.iter().enumerate() {
                for p in elem.params.iter() {
                    if p.default == Default::Required && !elem.values.contains_key(p.path.as_str())
                    {
                        return Err(ConfigError::Missing {
                            file: elem.file.clone(),
                            field: format!("{apath}.{i}.{}", p.path),
                            meaning: format!("{}; allowed: {}", p.doc, p.kind.allowed(p.unit)),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Apply `path=value` overrides (from `--set`), each checked against the schema.
    /// Array elements are addressed by index: `events.0.t_s=5`.
    pub fn apply_overrides(&mut self, overrides: &[(String, String)]) -> Result<(), ConfigError> {
        for (path, text) in overrides {
            let value = parse_override(text);
            self.set_one(path, value, Origin::Override)
                .map_err(|e| match e {
                    ConfigError::UnknownField { field, hint, .. } => ConfigError::BadOverride {
                        text: format!("{path}={text}"),
                        message: format!("unknown field `{field}`{hint}"),
                    },
                    other => other,
                })?;
        }
        self.check_complete()
    }

    /// Set one field by dotted path, with the same checks as a file value. Setting an
    /// element's kind re-checks the element against the new kind; its required fields
    /// must then be given by later calls before [`Resolved::check_complete`] passes.
    pub fn set_checked(
        &mut self,
        path: &str,
        raw: RawValue,
        origin: Origin,
    ) -> Result<(), ConfigError> {
        self.set_one(path, raw, origin)
    }

    fn set_one(&mut self, path: &str, raw: RawValue, origin: Origin) -> Result<(), ConfigError> {
        // Array element: `<array>.<index>.<field>`
        for (apath, elems) in self.arrays.iter_mut() {
            let prefix = format!("{apath}.");
            if let Some(rest) = path.strip_prefix(&prefix) {
                let (idx, field) = rest
                    .split_once('.')
                    .ok_or_else(|| unknown(path, origin.clone(), ""))?;
                let i: usize = idx.parse().map_err(|_| unknown(path, origin.clone(), ""))?;
                let n = elems.len();
                let elem = elems.get_mut(i).ok_or_else(|| {
                    unknown(
                        path,
                        origin.clone(),
                        &format!(" (the file has {n} elements in `{apath}`)"),
                    )
                })?;
                let prefix = format!("{apath}.{idx}.");
                let spec = self.specs.iter().find(|s| s.path == *apath);
                if let Some(spec) = spec.filter(|s| !s.discriminator.is_empty()) {
                    if field == spec.discriminator {
                        *elem =
                            rekind(elem, spec, raw, origin).map_err(|e| with_prefix(e, &prefix))?;
                        return Ok(());
                    }
                }
                // Errors name the whole path (`events.0.t_s`), as it was written.
                return elem
                    .set_one(field, raw, origin)
                    .map_err(|e| with_prefix(e, &prefix));
            }
        }
        let param = self
            .params
            .iter()
            .find(|p| p.path == path)
            .ok_or_else(|| unknown(path, origin.clone(), &hint(path, &self.params)))?
            .clone();
        let v = check(&param, raw, &origin)?;
        self.values.insert(param.path.as_str().into(), (v, origin));
        Ok(())
    }

    /// Whether `path` was given (in the file or by an override), not defaulted.
    pub fn is_given(&self, path: &str) -> bool {
        !matches!(self.origin(path), Origin::Default { .. })
    }

    pub fn get(&self, path: &str) -> Option<&Value> {
        self.values.get(path).map(|(v, _)| v)
    }
    pub fn origin(&self, path: &str) -> Origin {
        self.values
            .get(path)
            .map(|(_, o)| o.clone())
            .unwrap_or(Origin::Default {
                file: self.file.as_str().into(),
            })
    }
    /// A float field; panics only if the code asks for an undeclared path (a programming error).
    pub fn f64(&self, path: &str) -> f64 {
        match self.get(path) {
            Some(Value::Float(x)) => *x,
            Some(Value::Int(x)) => *x as f64,
            other => panic!("schema bug: `{path}` is not a float field ({other:?})"),
        }
    }
    pub fn opt_f64(&self, path: &str) -> Option<f64> {
        self.get(path).map(|_| self.f64(path))
    }
    pub fn int(&self, path: &str) -> i64 {
        match self.get(path) {
            Some(Value::Int(x)) => *x,
            other => panic!("schema bug: `{path}` is not an integer field ({other:?})"),
        }
    }
    pub fn bool(&self, path: &str) -> bool {
        match self.get(path) {
            Some(Value::Bool(x)) => *x,
            other => panic!("schema bug: `{path}` is not a boolean field ({other:?})"),
        }
    }
    pub fn text(&self, path: &str) -> &str {
        match self.get(path) {
            Some(Value::Text(x)) => x,
            other => panic!("schema bug: `{path}` is not a text field ({other:?})"),
        }
    }
    pub fn opt_text(&self, path: &str) -> Option<&str> {
        self.get(path).map(|_| self.text(path))
    }
    /// A [`Kind::List`] field (empty when unset).
    pub fn list(&self, path: &str) -> &[(RawValue, Origin)] {
        match self.get(path) {
            Some(Value::List(items)) => items,
            None => &[],
            other => panic!("schema bug: `{path}` is not a list field ({other:?})"),
        }
    }
    pub fn array(&self, path: &str) -> &[Resolved] {
        self.arrays.get(path).map(|v| v.as_slice()).unwrap_or(&[])
    }

    /// An error about a value that passed its own range check but conflicts with another
    /// (e.g. `i_max_pu` must exceed `i_th_pu`).
    pub fn invalid(
        &self,
        path: &str,
        message: impl Into<String>,
        allowed: impl Into<String>,
    ) -> ConfigError {
        ConfigError::Invalid {
            origin: self.origin(path),
            field: path.to_string(),
            message: message.into(),
            allowed: allowed.into(),
        }
    }

    /// Every value actually used, as nested JSON (for `summary.json`).
    pub fn to_json(&self) -> Json {
        let mut root = JsonMap::new();
        for (path, (v, _)) in &self.values {
            insert_nested(&mut root, path, v.to_json());
        }
        for (path, elems) in &self.arrays {
            let list: Vec<Json> = elems.iter().map(|e| e.to_json()).collect();
            insert_nested(&mut root, path, Json::Array(list));
        }
        Json::Object(root)
    }

    /// Every value as TOML text that reads back to the same `Resolved` (defaults written out).
    pub fn to_toml(&self) -> String {
        let j = self.to_json();
        toml::to_string(&j).unwrap_or_default()
    }
}

/// `e` with `prefix` put before the field it names.
fn with_prefix(e: ConfigError, prefix: &str) -> ConfigError {
    e.under(prefix)
}

/// The discriminator's own declaration (its value is checked against the variant names).
fn discriminator_param(spec: &ArraySpec) -> Param {
    Param::new(
        spec.discriminator,
        Kind::Text,
        Default::Required,
        "-",
        "element kind (checked above against the variant names)",
    )
}

/// A checked value back as the raw value it was read from.
fn raw_of_value(v: &Value) -> RawValue {
    match v {
        Value::Float(x) => RawValue::Float(*x),
        Value::Int(x) => RawValue::Int(*x),
        Value::Bool(x) => RawValue::Bool(*x),
        Value::Text(x) => RawValue::Text(x.clone()),
        Value::List(_) => RawValue::Other("an array"),
    }
}

/// `elem` re-read as the variant named by `raw`: every field it was given (in the file or
/// by an override) must be a field of the new kind and is re-checked against its
/// declaration there; the new kind's defaults are filled in; its required fields are left
/// for [`Resolved::check_complete`]. Field names in errors are relative to the element.
fn rekind(
    elem: &Resolved,
    spec: &ArraySpec,
    raw: RawValue,
    origin: Origin,
) -> Result<Resolved, ConfigError> {
    let names: Vec<&str> = spec.variants.iter().map(|v| v.name).collect();
    let disc = spec.discriminator;
    let name = match raw {
        RawValue::Text(s) => s,
        ref r => {
            return Err(ConfigError::WrongType {
                origin,
                field: disc.to_string(),
                expected: format!("a string, one of {}", names.join(", ")),
                found: r.describe(),
            })
        }
    };
    let Some(variant) = spec.variants.iter().find(|v| v.name == name) else {
        return Err(ConfigError::OutOfRange {
            origin,
            field: disc.to_string(),
            value: format!("\"{name}\""),
            allowed: format!("one of {}", names.join(", ")),
        });
    };
    let mut params = variant.params.clone();
    params.push(discriminator_param(spec));
    let mut given = BTreeMap::new();
    for (path, (v, o)) in &elem.values {
        if **path == *disc || matches!(o, Origin::Default { .. }) {
            continue;
        }
        let Some(p) = params.iter().find(|p| *p.path == **path) else {
            let known: Vec<&str> = variant.params.iter().map(|p| p.path.as_str()).collect();
            return Err(ConfigError::UnknownField {
                origin: o.clone(),
                field: path.to_string(),
                hint: format!(
                    " (not a field of {disc} = \"{name}\"; its fields: {})",
                    known.join(", ")
                ),
            });
        };
        given.insert(path.clone(), (check(p, raw_of_value(v), o)?, o.clone()));
    }
    given.insert(disc.into(), (Value::Text(name), origin));
    Resolved::fill(&elem.file, &params, given, BTreeMap::new(), false)
}

fn insert_nested(root: &mut JsonMap<String, Json>, path: &str, v: Json) {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop().unwrap_or(path);
    let mut cur = root;
    for p in parts {
        let e = cur
            .entry(p.to_string())
            .or_insert_with(|| Json::Object(JsonMap::new()));
        if !e.is_object() {
            *e = Json::Object(JsonMap::new());
        }
        cur = e.as_object_mut().expect("just made an object");
    }
    cur.insert(last.to_string(), v);
}

/// A value before it is checked against its declaration.
#[derive(Debug, Clone, PartialEq)]
pub enum RawValue {
    Float(f64),
    Int(i64),
    Bool(bool),
    Text(String),
    Other(&'static str),
}

impl RawValue {
    /// The value as a TOML file writes it (`0.25`, `"variable"`, `true`; a list as its size).
    pub fn describe(&self) -> String {
        match self {
            RawValue::Float(x) => format!("the number {x}"),
            RawValue::Int(x) => format!("the integer {x}"),
            RawValue::Bool(x) => format!("the boolean {x}"),
            RawValue::Text(s) => format!("the string \"{s}\""),
            RawValue::Other(t) => (*t).to_string(),
        }
    }
    fn to_json(&self) -> Json {
        match self {
            RawValue::Float(x) => json!(x),
            RawValue::Int(x) => json!(x),
            RawValue::Bool(x) => json!(x),
            RawValue::Text(x) => json!(x),
            RawValue::Other(t) => json!(t),
        }
    }
}

/// Read a `--set` value: TOML syntax if it parses (`5`, `true`, `"x"`), else a bare word.
pub fn parse_override(text: &str) -> RawValue {
    match DeValue::parse(text) {
        Ok(v) => raw_of(v.get_ref()),
        Err(_) => RawValue::Text(text.trim().to_string()),
    }
}

fn raw_of(v: &DeValue<'_>) -> RawValue {
    match v {
        DeValue::String(s) => RawValue::Text(s.to_string()),
        DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix())
            .map(RawValue::Int)
            .unwrap_or(RawValue::Other("an integer too large")),
        DeValue::Float(f) => RawValue::Float(parse_float(f.as_str())),
        DeValue::Boolean(b) => RawValue::Bool(*b),
        DeValue::Datetime(_) => RawValue::Other("a date-time"),
        DeValue::Array(_) => RawValue::Other("an array"),
        DeValue::Table(_) => RawValue::Other("a table"),
    }
}

fn parse_float(s: &str) -> f64 {
    let s = s.replace('_', "");
    match s.as_str() {
        "inf" | "+inf" => f64::INFINITY,
        "-inf" => f64::NEG_INFINITY,
        "nan" | "+nan" | "-nan" => f64::NAN,
        _ => s.parse().unwrap_or(f64::NAN),
    }
}

fn unknown(path: &str, origin: Origin, hint: &str) -> ConfigError {
    ConfigError::UnknownField {
        origin,
        field: path.to_string(),
        hint: hint.to_string(),
    }
}

/// Suggest the known keys of the same table.
fn hint(path: &str, params: &[Param]) -> String {
    let table = path.rsplit_once('.').map(|x| x.0).unwrap_or("");
    let siblings: Vec<&str> = params
        .iter()
        .filter_map(|p| {
            let t = p.path.rsplit_once('.').map(|x| x.0).unwrap_or("");
            (t == table).then(|| p.path.rsplit('.').next().unwrap_or(&p.path))
        })
        .collect();
    if siblings.is_empty() {
        String::new()
    } else {
        format!(
            " (known fields{}: {})",
            if table.is_empty() {
                String::new()
            } else {
                format!(" of [{table}]")
            },
            siblings.join(", ")
        )
    }
}

/// Check one raw value against its declaration.
fn check(p: &Param, raw: RawValue, origin: &Origin) -> Result<Value, ConfigError> {
    let wrong = |raw: &RawValue| ConfigError::WrongType {
        origin: origin.clone(),
        field: p.path.clone(),
        expected: format!("{} ({})", p.kind.expected(), p.kind.allowed(p.unit)),
        found: raw.describe(),
    };
    let out_of_range = |v: &Value| ConfigError::OutOfRange {
        origin: origin.clone(),
        field: p.path.clone(),
        value: v.describe(),
        allowed: p.kind.allowed(p.unit),
    };
    match &p.kind {
        Kind::Float {
            min,
            max,
            min_exclusive,
            max_exclusive,
        } => {
            let x = match raw {
                RawValue::Float(x) => x,
                RawValue::Int(i) => i as f64,
                ref r => return Err(wrong(r)),
            };
            let v = Value::Float(x);
            let lo_ok = if *min_exclusive { x > *min } else { x >= *min };
            let hi_ok = if *max_exclusive { x < *max } else { x <= *max };
            if !x.is_finite() || !lo_ok || !hi_ok {
                return Err(out_of_range(&v));
            }
            Ok(v)
        }
        Kind::Int { min, max } => {
            let i = match raw {
                RawValue::Int(i) => i,
                ref r => return Err(wrong(r)),
            };
            let v = Value::Int(i);
            if i < *min || i > *max {
                return Err(out_of_range(&v));
            }
            Ok(v)
        }
        Kind::Bool => match raw {
            RawValue::Bool(b) => Ok(Value::Bool(b)),
            ref r => Err(wrong(r)),
        },
        Kind::Choice(words) => match raw {
            RawValue::Text(s) => {
                if words.contains(&s.as_str()) {
                    Ok(Value::Text(s))
                } else {
                    Err(out_of_range(&Value::Text(s)))
                }
            }
            ref r => Err(wrong(r)),
        },
        Kind::Text => match raw {
            RawValue::Text(s) => Ok(Value::Text(s)),
            ref r => Err(wrong(r)),
        },
        // Lists come only from a file's arrays (see `list_value`), never from one scalar.
        Kind::List => Err(wrong(&raw)),
    }
}

/// A [`Kind::List`] value from a TOML array: every element a scalar, each keeping its position.
fn list_value(
    ctx: &Ctx<'_>,
    p: &Param,
    items: &toml::de::DeArray<'_>,
) -> Result<Value, ConfigError> {
    let mut out = Vec::new();
    for item in items.iter() {
        let origin = ctx.origin(item.span());
        let raw = raw_of(item.get_ref());
        if matches!(raw, RawValue::Other(_)) {
            return Err(ConfigError::WrongType {
                origin,
                field: p.path.clone(),
                expected: p.kind.allowed(p.unit),
                found: format!("an element that is {}", raw.describe()),
            });
        }
        out.push((raw, origin));
    }
    Ok(Value::List(out))
}

fn walk(
    ctx: &Ctx<'_>,
    schema: &Schema,
    params: &[Param],
    prefix: &str,
    table: &DeTable<'_>,
    given: &mut Given,
    arrays: &mut BTreeMap<String, Vec<Resolved>>,
) -> Result<(), ConfigError> {
    for (key, value) in table.iter() {
        let path = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        let origin = ctx.origin(key.span());
        if schema.opaque.contains(&path) {
            continue;
        }
        // An array of tables first: a key may be declared both as an array and as a
        // scalar (`relays = "all_lines"` or `[[relays]]`).
        let array_of_tables =
            matches!(value.get_ref(), DeValue::Array(_)) && schema.array(&path).is_some();
        if let Some(p) = params
            .iter()
            .find(|p| p.path == path)
            .filter(|_| !array_of_tables)
        {
            let v = match (&p.kind, value.get_ref()) {
                (Kind::List, DeValue::Array(items)) => list_value(ctx, p, items)?,
                _ => check(p, raw_of(value.get_ref()), &ctx.origin(value.span()))?,
            };
            given.insert(path.into(), (v, origin));
            continue;
        }
        match value.get_ref() {
            DeValue::Table(t)
                if params
                    .iter()
                    .any(|p| p.path.starts_with(&format!("{path}."))) =>
            {
                walk(ctx, schema, params, &path, t, given, arrays)?;
            }
            DeValue::Array(items) if schema.array(&path).is_some() => {
                let spec = schema.array(&path).expect("checked above");
                let mut out = Vec::new();
                for (i, item) in items.iter().enumerate() {
                    // Errors name the element by index (`events.0.duration_s`).
                    let prefix = format!("{path}.{i}.");
                    out.push(array_element(ctx, spec, item).map_err(|e| e.under(&prefix))?);
                }
                arrays.insert(path, out);
            }
            _ => return Err(unknown(&path, origin, &hint(&path, params))),
        }
    }
    Ok(())
}

fn array_element(
    ctx: &Ctx<'_>,
    spec: &ArraySpec,
    item: &Spanned<DeValue<'_>>,
) -> Result<Resolved, ConfigError> {
    let origin = ctx.origin(item.span());
    let DeValue::Table(t) = item.get_ref() else {
        return Err(ConfigError::WrongType {
            origin,
            // The caller puts the element's path (`events.0`) in front.
            field: String::new(),
            expected: "an array of tables".into(),
            found: raw_of(item.get_ref()).describe(),
        });
    };
    if spec.discriminator.is_empty() {
        // Untagged: every element has the fields of the single variant.
        let variant = spec
            .variants
            .first()
            .expect("schema bug: an untagged array declares one variant");
        return element_of(ctx, spec, variant, t, &origin, variant.params.clone());
    }
    let names: Vec<&str> = spec.variants.iter().map(|v| v.name).collect();
    let disc_field = spec.discriminator.to_string();
    let kind = t
        .iter()
        .find(|(k, _)| k.get_ref() == spec.discriminator)
        .map(|(_, v)| v);
    let Some(kind) = kind else {
        return Err(ConfigError::Missing {
            file: format!("{} (element at {})", ctx.file, origin),
            field: disc_field,
            meaning: format!("one of {}", names.join(", ")),
        });
    };
    let kind_origin = ctx.origin(kind.span());
    let Some(name) = kind.get_ref().as_str() else {
        return Err(ConfigError::WrongType {
            origin: kind_origin,
            field: disc_field,
            expected: format!("a string, one of {}", names.join(", ")),
            found: raw_of(kind.get_ref()).describe(),
        });
    };
    let Some(variant) = spec.variants.iter().find(|v| v.name == name) else {
        return Err(ConfigError::OutOfRange {
            origin: kind_origin,
            field: disc_field,
            value: format!("\"{name}\""),
            allowed: format!("one of {}", names.join(", ")),
        });
    };
    let mut params = variant.params.clone();
    params.push(discriminator_param(spec));
    element_of(ctx, spec, variant, t, &origin, params)
}

/// Read one element's table against `params` (the variant's fields, plus the discriminator
/// for a tagged array).
fn element_of(
    ctx: &Ctx<'_>,
    spec: &ArraySpec,
    variant: &crate::schema::Variant,
    t: &DeTable<'_>,
    origin: &Origin,
    params: Vec<Param>,
) -> Result<Resolved, ConfigError> {
    let name = variant.name;
    let mut given = BTreeMap::new();
    let mut sub = BTreeMap::new();
    let sub_schema = Schema {
        params: params.clone(),
        arrays: vec![],
        opaque: vec![],
    };
    walk(ctx, &sub_schema, &params, "", t, &mut given, &mut sub)?;
    Resolved::complete(
        &format!("{} ({}: {})", ctx.file, spec.path, origin),
        &params,
        given,
        sub,
    )
    .map_err(|e| match e {
        ConfigError::Missing { field, meaning, .. } => ConfigError::Missing {
            file: if spec.discriminator.is_empty() {
                format!("{} (`{}` element at {origin})", ctx.file, spec.path)
            } else {
                format!(
                    "{} (`{}` element `{name}` at {origin})",
                    ctx.file, spec.path
                )
            },
            field,
            meaning,
        },
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schema() -> Schema {
        let mut s = Schema::new();
        s.extend([
            Param::new(
                "a.x_pu",
                Kind::positive(10.0),
                Default::Float(1.0),
                "pu",
                "x",
            ),
            Param::new(
                "a.n",
                Kind::Int { min: 1, max: 5 },
                Default::Int(2),
                "-",
                "n",
            ),
            Param::new(
                "b.kind",
                Kind::Choice(&["p", "q"]),
                Default::Text("p"),
                "-",
                "k",
            ),
            Param::new(
                "b.req",
                Kind::float(-1.0, 1.0),
                Default::Required,
                "pu",
                "r",
            ),
        ]);
        s.arrays.push(ArraySpec {
            path: "ev".into(),
            discriminator: "kind",
            doc: "events",
            variants: vec![
                crate::Variant {
                    name: "jump",
                    doc: "a jump",
                    params: vec![Param::new(
                        "t_s",
                        Kind::float(0.0, 100.0),
                        Default::Required,
                        "s",
                        "time",
                    )],
                },
                crate::Variant {
                    name: "step",
                    doc: "a step",
                    params: vec![
                        Param::new(
                            "t_s",
                            Kind::float(0.0, 100.0),
                            Default::Required,
                            "s",
                            "time",
                        ),
                        Param::new(
                            "dp",
                            Kind::float(-1.0, 1.0),
                            Default::Required,
                            "pu",
                            "size",
                        ),
                        Param::new(
                            "w",
                            Kind::float(0.0, 1.0),
                            Default::Float(0.5),
                            "-",
                            "weight",
                        ),
                    ],
                },
            ],
        });
        s
    }

    #[test]
    fn a_key_may_be_a_choice_or_an_array_of_tables() {
        let mut s = schema();
        s.extend([Param::new(
            "relays",
            Kind::Choice(&["all_lines"]),
            Default::Unset,
            "-",
            "all",
        )]);
        s.arrays.push(ArraySpec {
            path: "relays".into(),
            discriminator: "",
            doc: "relays",
            variants: vec![crate::Variant {
                name: "",
                doc: "a relay",
                params: vec![Param::new(
                    "from",
                    Kind::Int { min: 1, max: 99 },
                    Default::Required,
                    "-",
                    "bus",
                )],
            }],
        });
        let r = Resolved::from_toml(&s, "f.toml", "b.req = 0\nrelays = 'all_lines'\n").unwrap();
        assert_eq!(r.text("relays"), "all_lines");
        assert!(r.array("relays").is_empty());
        let r = Resolved::from_toml(&s, "f.toml", "b.req = 0\n[[relays]]\nfrom = 7\n").unwrap();
        assert_eq!(r.array("relays").len(), 1);
        assert!(r.get("relays").is_none());
        let e = Resolved::from_toml(&s, "f.toml", "b.req = 0\nrelays = 'some'\n").unwrap_err();
        assert!(e.to_string().contains("all_lines"), "{e}");
    }

    #[test]
    fn changing_an_elements_kind_rechecks_it() {
        let text = "b.req = 0\n[[ev]]\nkind = 'jump'\nt_s = 8\n";
        let base = Resolved::from_toml(&schema(), "f.toml", text).unwrap();
        let set = |sets: &[(&str, &str)]| {
            let sets: Vec<(String, String)> = sets
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect();
            let mut r = base.clone();
            r.apply_overrides(&sets).map(|()| r)
        };
        // The new kind's required field is missing: named with its index and range.
        let e = set(&[("ev.0.kind", "step")]).unwrap_err();
        assert!(
            matches!(&e, ConfigError::Missing { field, meaning, .. }
                if field == "ev.0.dp" && meaning.contains("[-1, 1] pu")),
            "{e}"
        );
        // Given by a later override: the new kind with its defaults, the old t_s kept.
        let r = set(&[("ev.0.kind", "step"), ("ev.0.dp", "0.25")]).unwrap();
        let ev = &r.array("ev")[0];
        assert_eq!(
            (ev.text("kind"), ev.f64("dp"), ev.f64("w"), ev.f64("t_s")),
            ("step", 0.25, 0.5, 8.0)
        );
        // Back to a kind without `dp`: the given field is an error naming it.
        let e = set(&[
            ("ev.0.kind", "step"),
            ("ev.0.dp", "0.25"),
            ("ev.0.kind", "jump"),
        ])
        .unwrap_err();
        assert!(
            matches!(&e, ConfigError::BadOverride { message, .. }
                if message.contains("unknown field `ev.0.dp`")),
            "{e}"
        );
        let e = set(&[("ev.0.kind", "nope")]).unwrap_err();
        assert!(
            matches!(&e, ConfigError::OutOfRange { field, allowed, .. }
                if field == "ev.0.kind" && allowed == "one of jump, step"),
            "{e}"
        );
        let e = set(&[("ev.0.kind", "3")]).unwrap_err();
        assert!(
            matches!(&e, ConfigError::WrongType { field, .. } if field == "ev.0.kind"),
            "{e}"
        );
        // set_checked alone leaves the check to check_complete.
        let mut r = base.clone();
        r.set_checked("ev.0.kind", RawValue::Text("step".into()), Origin::Override)
            .unwrap();
        assert!(matches!(
            r.check_complete(),
            Err(ConfigError::Missing { .. })
        ));
    }

    #[test]
    fn element_errors_name_the_indexed_path() {
        let field_of = |text: &str| -> String {
            match Resolved::from_toml(&schema(), "f.toml", text).unwrap_err() {
                ConfigError::UnknownField { field, .. }
                | ConfigError::WrongType { field, .. }
                | ConfigError::OutOfRange { field, .. }
                | ConfigError::Missing { field, .. }
                | ConfigError::Invalid { field, .. } => field,
                other => panic!("{other}"),
            }
        };
        let head = "b.req = 0\n[[ev]]\nkind = 'jump'\nt_s = 1\n[[ev]]\n";
        assert_eq!(
            field_of(&format!("{head}kind = 'step'\nt_s = 1\n")),
            "ev.1.dp"
        );
        assert_eq!(
            field_of(&format!("{head}kind = 'jump'\nt_s = 200\n")),
            "ev.1.t_s"
        );
        assert_eq!(
            field_of(&format!("{head}kind = 'jump'\nt_s = 'x'\n")),
            "ev.1.t_s"
        );
        assert_eq!(
            field_of(&format!("{head}kind = 'jump'\nt_s = 1\nbogus = 1\n")),
            "ev.1.bogus"
        );
        assert_eq!(field_of(&format!("{head}kind = 'zz'\n")), "ev.1.kind");
        assert_eq!(field_of(&format!("{head}t_s = 1\n")), "ev.1.kind");
        assert_eq!(field_of("b.req = 0\nev = [1]\n"), "ev.0");
    }

    #[test]
    fn duplicate_keys_name_the_key_and_line() {
        let e =
            Resolved::from_toml(&schema(), "f.toml", "b.req = 0\n[a]\nn = 3\nn = 4\n").unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("f.toml:4:"), "{msg}");
        assert!(msg.contains("`n`"), "{msg}");
    }

    #[test]
    fn defaults_and_given_values() {
        let r = Resolved::from_toml(&schema(), "f.toml", "[b]\nreq = 0.5\n[a]\nn = 3\n").unwrap();
        assert_eq!(r.f64("a.x_pu"), 1.0);
        assert_eq!(r.int("a.n"), 3);
        assert_eq!(r.text("b.kind"), "p");
        assert_eq!(r.f64("b.req"), 0.5);
        assert_eq!(
            r.origin("a.n"),
            Origin::File {
                file: "f.toml".into(),
                line: 4,
                col: 1
            }
        );
    }

    #[test]
    fn unknown_key_names_file_and_line() {
        let e =
            Resolved::from_toml(&schema(), "f.toml", "[b]\nreq = 0.5\nbogus = 1\n").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("f.toml:3:1: unknown field `b.bogus`"),
            "{msg}"
        );
        assert!(msg.contains("kind, req"), "{msg}");
    }

    /// An opaque key is left to another reader, whatever it holds; its neighbours are still
    /// checked.
    #[test]
    fn opaque_keys_are_skipped_and_nothing_else() {
        let mut sc = schema();
        sc.opaque.push("b.inline".into());
        let text = "[b]\nreq = 0.5\n[[b.inline]]\nanything = 'goes'\nn = 3\n";
        let r = Resolved::from_toml(&sc, "f.toml", text).unwrap();
        assert_eq!(r.f64("b.req"), 0.5);
        let e = Resolved::from_toml(&sc, "f.toml", "[b]\nreq = 0.5\ninlin = 1\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `b.inlin`"), "{e}");
        let e = Resolved::from_toml(&schema(), "f.toml", text).unwrap_err();
        assert!(e.to_string().contains("unknown field `b.inline`"), "{e}");
    }

    #[test]
    fn out_of_range_and_nan_rejected_with_range() {
        let e = Resolved::from_toml(&schema(), "f.toml", "[b]\nreq = 0.5\n[a]\nx_pu = -2\n")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.toml:4:8: field `a.x_pu` = -2 is out of range; allowed: (0, 10] pu"
        );
        let e = Resolved::from_toml(&schema(), "f.toml", "b.req = nan\n").unwrap_err();
        assert!(matches!(e, ConfigError::OutOfRange { .. }), "{e}");
        let e = Resolved::from_toml(&schema(), "f.toml", "b.req = 'x'\n").unwrap_err();
        assert!(matches!(e, ConfigError::WrongType { .. }), "{e}");
    }

    #[test]
    fn missing_required_field() {
        let e = Resolved::from_toml(&schema(), "f.toml", "").unwrap_err();
        assert!(
            matches!(&e, ConfigError::Missing { field, .. } if field == "b.req"),
            "{e}"
        );
    }

    #[test]
    fn syntax_error_has_position() {
        let e = Resolved::from_toml(&schema(), "f.toml", "[b]\nreq = = 1\n").unwrap_err();
        assert!(matches!(e, ConfigError::Syntax { line: 2, .. }), "{e}");
    }

    #[test]
    fn arrays_of_tables_and_overrides() {
        let text = "b.req = 0\n[[ev]]\nkind = 'jump'\nt_s = 8\n";
        let mut r = Resolved::from_toml(&schema(), "f.toml", text).unwrap();
        assert_eq!(r.array("ev")[0].f64("t_s"), 8.0);
        r.apply_overrides(&[
            ("ev.0.t_s".into(), "4.5".into()),
            ("b.kind".into(), "q".into()),
        ])
        .unwrap();
        assert_eq!(r.array("ev")[0].f64("t_s"), 4.5);
        let e = r
            .apply_overrides(&[("ev.0.t_s".into(), "-1".into())])
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "command line (--set): field `ev.0.t_s` = -1 is out of range; allowed: [0, 100] s"
        );
        assert_eq!(r.text("b.kind"), "q");
        let e = r
            .apply_overrides(&[("b.kind".into(), "z".into())])
            .unwrap_err();
        assert!(matches!(e, ConfigError::OutOfRange { .. }));
        let e = r
            .apply_overrides(&[("b.nope".into(), "1".into())])
            .unwrap_err();
        assert!(matches!(e, ConfigError::BadOverride { .. }));
        let e = Resolved::from_toml(&schema(), "f.toml", "b.req = 0\n[[ev]]\nkind = 'x'\n")
            .unwrap_err();
        assert!(e.to_string().contains("one of jump"), "{e}");
        let e = Resolved::from_toml(&schema(), "f.toml", "b.req = 0\n[[ev]]\nkind = 'jump'\n")
            .unwrap_err();
        assert!(e.to_string().contains("`ev.0.t_s`"), "{e}");
    }

    fn list_schema() -> Schema {
        let mut s = Schema::new();
        s.extend([Param::new("vals", Kind::List, Default::Unset, "-", "v")]);
        s.arrays.push(ArraySpec {
            path: "m".into(),
            discriminator: "",
            doc: "untagged",
            variants: vec![crate::Variant {
                name: "m",
                doc: "one",
                params: vec![
                    Param::new("p", Kind::Text, Default::Required, "-", "p"),
                    Param::new("lo", Kind::float(0.0, 1.0), Default::Float(0.0), "-", "lo"),
                ],
            }],
        });
        s
    }

    #[test]
    fn lists_keep_each_element_and_its_position() {
        let text = "vals = [1, 2.5,\n  'x', true]\n";
        let r = Resolved::from_toml(&list_schema(), "f.toml", text).unwrap();
        let items = r.list("vals");
        let raws: Vec<&RawValue> = items.iter().map(|(r, _)| r).collect();
        assert_eq!(
            raws,
            [
                &RawValue::Int(1),
                &RawValue::Float(2.5),
                &RawValue::Text("x".into()),
                &RawValue::Bool(true)
            ]
        );
        assert_eq!(
            items[2].1,
            Origin::File {
                file: "f.toml".into(),
                line: 2,
                col: 3
            }
        );
        assert_eq!(r.to_json()["vals"], json!([1, 2.5, "x", true]));
        let back = Resolved::from_toml(&list_schema(), "f.toml", &r.to_toml()).unwrap();
        assert_eq!(back.to_json(), r.to_json());
        assert!(Resolved::defaults(&list_schema(), "d")
            .unwrap()
            .list("vals")
            .is_empty());
        let e = Resolved::from_toml(&list_schema(), "f.toml", "vals = [1, [2]]\n").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("f.toml:1:12: field `vals` must be"),
            "{e}"
        );
        let e = Resolved::from_toml(&list_schema(), "f.toml", "vals = 3\n").unwrap_err();
        assert!(matches!(e, ConfigError::WrongType { .. }), "{e}");
    }

    #[test]
    fn untagged_arrays_need_no_discriminator() {
        let text = "m = [{ p = 'a', lo = 0.5 }, { p = 'b' }]\n";
        let r = Resolved::from_toml(&list_schema(), "f.toml", text).unwrap();
        let m = r.array("m");
        assert_eq!((m[0].text("p"), m[0].f64("lo")), ("a", 0.5));
        assert_eq!((m[1].text("p"), m[1].f64("lo")), ("b", 0.0));
        let e = Resolved::from_toml(&list_schema(), "f.toml", "m = [{ lo = 0.5 }]\n").unwrap_err();
        assert!(
            matches!(&e, ConfigError::Missing { field, .. } if field == "m.0.p"),
            "{e}"
        );
        let e = Resolved::from_toml(&list_schema(), "f.toml", "m = [{ p = 'a', kind = 'x' }]\n")
            .unwrap_err();
        assert!(e.to_string().contains("unknown field `m.0.kind`"), "{e}");
        let md = list_schema().markdown("T", "i");
        assert!(
            md.contains("## `[[m]]`\n\nuntagged\n") && !md.contains("###"),
            "{md}"
        );
    }

    #[test]
    fn toml_round_trip() {
        let r = Resolved::from_toml(
            &schema(),
            "f.toml",
            "b.req = 0.25\n[[ev]]\nkind = 'jump'\nt_s = 8\n",
        )
        .unwrap();
        let back = Resolved::from_toml(&schema(), "f.toml", &r.to_toml()).unwrap();
        assert_eq!(back.to_json(), r.to_json());
    }
}
