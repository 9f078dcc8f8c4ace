//! Named columns of equal length: the typed form of every tabular result (sweep rows, traces).
//! The CSV and Parquet codecs live in `gfmswing-store`.

/// One column. A float column's missing value is NaN (an empty CSV cell, a Parquet null).
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    F64(Vec<f64>),
    /// Booleans, `None` where there is no value (a failed sweep point).
    Bool(Vec<Option<bool>>),
    Text(Vec<String>),
    /// Integers, `None` where there is no value (an empty CSV cell, a Parquet null; the
    /// Parquet column is always declared nullable so that every file of a kind has one schema).
    I64(Vec<Option<i64>>),
}

impl Column {
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::Bool(v) => v.len(),
            Column::Text(v) => v.len(),
            Column::I64(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Append `other`'s values (same variant).
    pub fn extend_from(&mut self, other: &Column) -> Result<(), TableError> {
        match (self, other) {
            (Column::F64(a), Column::F64(b)) => a.extend_from_slice(b),
            (Column::Bool(a), Column::Bool(b)) => a.extend_from_slice(b),
            (Column::Text(a), Column::Text(b)) => a.extend_from_slice(b),
            (Column::I64(a), Column::I64(b)) => a.extend_from_slice(b),
            _ => {
                return Err(TableError::ColumnType {
                    column: String::new(),
                })
            }
        }
        Ok(())
    }
}

/// Two tables that cannot be joined.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error("columns differ: [{have}] vs [{other}]")]
    Columns { have: String, other: String },
    #[error("column `{column}`: column types differ")]
    ColumnType { column: String },
}

/// Named columns of equal length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub columns: Vec<(String, Column)>,
}

impl Table {
    pub fn push(&mut self, name: &str, c: Column) {
        self.columns.push((name.to_string(), c));
    }
    pub fn rows(&self) -> usize {
        self.columns.first().map(|(_, c)| c.len()).unwrap_or(0)
    }
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, c)| c)
    }
    /// Append the rows of `other`, which must have the same columns in the same order.
    pub fn append(&mut self, other: &Table) -> Result<(), TableError> {
        let names = |t: &Table| t.columns.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
        if names(self) != names(other) {
            return Err(TableError::Columns {
                have: names(self).join(", "),
                other: names(other).join(", "),
            });
        }
        for ((n, a), (_, b)) in self.columns.iter_mut().zip(&other.columns) {
            a.extend_from(b)
                .map_err(|_| TableError::ColumnType { column: n.clone() })?;
        }
        Ok(())
    }

    /// The rows `order` of this table, in that order.
    pub fn take_rows(&self, order: &[usize]) -> Table {
        let mut out = Table::default();
        for (name, c) in &self.columns {
            let col = match c {
                Column::F64(v) => Column::F64(order.iter().map(|&r| v[r]).collect()),
                Column::Bool(v) => Column::Bool(order.iter().map(|&r| v[r]).collect()),
                Column::Text(v) => Column::Text(order.iter().map(|&r| v[r].clone()).collect()),
                Column::I64(v) => Column::I64(order.iter().map(|&r| v[r]).collect()),
            };
            out.push(name, col);
        }
        out
    }
}
