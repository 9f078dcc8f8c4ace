//! CSV and Parquet codecs of [`Table`]: both files are written from one description, so they
//! always hold the same columns and values.

use std::fmt::Write as _;
use std::sync::Arc;

use arrow::array::{Array, ArrayRef, BooleanArray, Float64Array, Int64Array, StringArray};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use gfmswing_study::table::{Column, Table};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::errors::ParquetError;
use parquet::file::properties::WriterProperties;

fn cell(c: &Column, k: usize, out: &mut String) {
    match c {
        Column::F64(v) => {
            let _ = write!(out, "{}", v[k]);
        }
        Column::I64(v) => {
            if let Some(x) = v[k] {
                let _ = write!(out, "{x}");
            }
        }
        Column::Bool(v) => out.push_str(if v[k] { "true" } else { "false" }),
        Column::Text(v) => {
            let s = &v[k];
            if s.contains([',', '"', '\n']) {
                out.push('"');
                out.push_str(&s.replace('"', "\"\""));
                out.push('"');
            } else {
                out.push_str(s);
            }
        }
    }
}

/// Reading and writing a [`Table`] as CSV and Parquet.
pub trait TableIo: Sized {
    /// CSV text; floats in Rust's shortest round-trip form (deterministic, lossless).
    fn to_csv(&self) -> String;
    /// Parquet bytes (Snappy-compressed, one row group).
    fn to_parquet(&self) -> Result<Vec<u8>, ParquetError>;
    /// Read back a Parquet file written by [`TableIo::to_parquet`].
    fn from_parquet(bytes: Vec<u8>) -> Result<Self, ParquetError>;
    /// Parquet bytes carrying `tags` as the file's key-value metadata.
    fn to_parquet_tagged(&self, tags: &[(&str, &str)]) -> Result<Vec<u8>, ParquetError>;
}

/// The key-value metadata of a Parquet file.
pub fn parquet_tags(bytes: &[u8]) -> Result<Vec<(String, String)>, ParquetError> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let r = SerializedFileReader::new(bytes::Bytes::copy_from_slice(bytes))?;
    Ok(r.metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default())
}

impl TableIo for Table {
    fn to_csv(&self) -> String {
        let mut s = String::new();
        let names: Vec<&str> = self.columns.iter().map(|(n, _)| n.as_str()).collect();
        s.push_str(&names.join(","));
        s.push('\n');
        for k in 0..self.rows() {
            for (j, (_, c)) in self.columns.iter().enumerate() {
                if j > 0 {
                    s.push(',');
                }
                cell(c, k, &mut s);
            }
            s.push('\n');
        }
        s
    }

    fn to_parquet(&self) -> Result<Vec<u8>, ParquetError> {
        self.to_parquet_tagged(&[])
    }

    fn to_parquet_tagged(&self, tags: &[(&str, &str)]) -> Result<Vec<u8>, ParquetError> {
        let fields: Vec<Field> = self
            .columns
            .iter()
            .map(|(n, c)| {
                let (t, nullable) = match c {
                    Column::F64(_) => (DataType::Float64, false),
                    Column::Bool(_) => (DataType::Boolean, false),
                    Column::Text(_) => (DataType::Utf8, false),
                    Column::I64(_) => (DataType::Int64, true),
                };
                Field::new(n, t, nullable)
            })
            .collect();
        let arrays: Vec<ArrayRef> = self
            .columns
            .iter()
            .map(|(_, c)| -> ArrayRef {
                match c {
                    Column::F64(v) => Arc::new(Float64Array::from(v.clone())),
                    Column::Bool(v) => Arc::new(BooleanArray::from(v.clone())),
                    Column::Text(v) => Arc::new(StringArray::from(v.clone())),
                    Column::I64(v) => Arc::new(Int64Array::from(v.clone())),
                }
            })
            .collect();
        let schema = Arc::new(Schema::new(fields));
        let batch = RecordBatch::try_new(schema.clone(), arrays)?;
        let kv: Vec<parquet::file::metadata::KeyValue> = tags
            .iter()
            .map(|(k, v)| parquet::file::metadata::KeyValue::new(k.to_string(), v.to_string()))
            .collect();
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata((!kv.is_empty()).then_some(kv))
            .build();
        let mut buf = Vec::new();
        let mut w = ArrowWriter::try_new(&mut buf, schema, Some(props))?;
        w.write(&batch)?;
        w.close()?;
        Ok(buf)
    }

    fn from_parquet(bytes: Vec<u8>) -> Result<Table, ParquetError> {
        use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
        let bad = |what: &str| ParquetError::General(format!("bad {what} column"));
        let reader =
            ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes))?.build()?;
        let mut t = Table::default();
        for batch in reader {
            let batch = batch?;
            for (j, f) in batch.schema().fields().iter().enumerate() {
                let a = batch.column(j);
                let col = match f.data_type() {
                    DataType::Float64 => Column::F64(
                        a.as_any()
                            .downcast_ref::<Float64Array>()
                            .ok_or_else(|| bad("f64"))?
                            .values()
                            .to_vec(),
                    ),
                    DataType::Boolean => {
                        let b = a
                            .as_any()
                            .downcast_ref::<BooleanArray>()
                            .ok_or_else(|| bad("bool"))?;
                        Column::Bool((0..b.len()).map(|k| b.value(k)).collect())
                    }
                    DataType::Utf8 => {
                        let s = a
                            .as_any()
                            .downcast_ref::<StringArray>()
                            .ok_or_else(|| bad("text"))?;
                        Column::Text((0..s.len()).map(|k| s.value(k).to_string()).collect())
                    }
                    DataType::Int64 => {
                        let x = a
                            .as_any()
                            .downcast_ref::<Int64Array>()
                            .ok_or_else(|| bad("i64"))?;
                        Column::I64(
                            (0..x.len())
                                .map(|k| (!x.is_null(k)).then(|| x.value(k)))
                                .collect(),
                        )
                    }
                    other => {
                        return Err(ParquetError::General(format!(
                            "unsupported column type {other}"
                        )))
                    }
                };
                match t.columns.iter_mut().find(|(n, _)| n == f.name()) {
                    Some((_, existing)) => existing.extend_from(&col).map_err(|_| {
                        ParquetError::General("column type changed between batches".into())
                    })?,
                    None => t.columns.push((f.name().clone(), col)),
                }
            }
        }
        Ok(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_and_parquet_round_trip() {
        let mut t = Table::default();
        t.push("t_s", Column::F64(vec![0.0, 0.1, 1.0 / 3.0]));
        t.push("flag", Column::Bool(vec![true, false, true]));
        t.push(
            "name",
            Column::Text(vec!["a".into(), "b,c".into(), "d\"e".into()]),
        );
        assert_eq!(
            t.to_csv(),
            "t_s,flag,name\n0,true,a\n0.1,false,\"b,c\"\n0.3333333333333333,true,\"d\"\"e\"\n"
        );
        t.push("n", Column::I64(vec![Some(-3), None, Some(i64::MAX)]));
        assert!(t
            .to_csv()
            .starts_with("t_s,flag,name,n\n0,true,a,-3\n0.1,false,\"b,c\",\n"));
        let back = Table::from_parquet(t.to_parquet().unwrap()).unwrap();
        assert_eq!(back, t);
        let mut twice = t.clone();
        twice.append(&t).unwrap();
        assert_eq!(twice.rows(), 6);
        assert_eq!(
            twice.column("n"),
            Some(&Column::I64(vec![
                Some(-3),
                None,
                Some(i64::MAX),
                Some(-3),
                None,
                Some(i64::MAX)
            ]))
        );
        let mut other = Table::default();
        other.push("t_s", Column::F64(vec![]));
        assert!(twice.append(&other).is_err(), "different columns");
        assert_eq!(
            t.to_parquet().unwrap(),
            t.to_parquet().unwrap(),
            "deterministic bytes"
        );
        let tagged = t.to_parquet_tagged(&[("k", "v1")]).unwrap();
        let tags = parquet_tags(&tagged).unwrap();
        assert!(
            tags.contains(&("k".to_string(), "v1".to_string())),
            "{tags:?}"
        );
        assert_eq!(Table::from_parquet(tagged).unwrap(), t);
        assert!(!parquet_tags(&t.to_parquet().unwrap())
            .unwrap()
            .iter()
            .any(|(k, _)| k == "k"));
    }
}
