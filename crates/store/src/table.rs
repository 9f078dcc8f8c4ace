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

/// A float as every CSV of gfmswing writes it, so that data tools infer a float column
/// without hints: Rust's shortest representation that reads back to the same bits, with
/// `.0` added to an integral value (`8.0`, not `8`); `inf` and `-inf` for infinities; NaN
/// (a missing value) as nothing, an empty cell.
pub struct CsvFloat(pub f64);

impl std::fmt::Display for CsvFloat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x.is_nan() {
            return Ok(());
        }
        if x.is_infinite() {
            return f.write_str(if x > 0.0 { "inf" } else { "-inf" });
        }
        let s = format!("{x}");
        f.write_str(&s)?;
        if !s.contains(['.', 'e', 'E']) {
            f.write_str(".0")?;
        }
        Ok(())
    }
}

fn cell(c: &Column, k: usize, out: &mut String) {
    match c {
        Column::F64(v) => {
            let _ = write!(out, "{}", CsvFloat(v[k]));
        }
        Column::I64(v) => {
            if let Some(x) = v[k] {
                let _ = write!(out, "{x}");
            }
        }
        Column::Bool(v) => out.push_str(match v[k] {
            Some(true) => "true",
            Some(false) => "false",
            None => "",
        }),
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
    /// CSV text; floats in Rust's shortest round-trip form with `.0` on integral values
    /// ([`CsvFloat`]: deterministic, lossless), missing values (NaN, no integer, no boolean)
    /// as empty cells.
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
                // Every column is nullable: NaN (a missing value, as in the CSV) is written as
                // null and read back as NaN; an empty text value (no value: a failed sweep
                // point's verdict, a row outside a switching's `side`) as null and read
                // back as empty, as the CSV's empty cell reads.
                let (t, nullable) = match c {
                    Column::F64(_) => (DataType::Float64, true),
                    Column::Bool(_) => (DataType::Boolean, true),
                    Column::Text(_) => (DataType::Utf8, true),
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
                    Column::F64(v) => Arc::new(Float64Array::from(
                        v.iter()
                            .map(|x| (!x.is_nan()).then_some(*x))
                            .collect::<Vec<_>>(),
                    )),
                    Column::Bool(v) => Arc::new(BooleanArray::from(v.clone())),
                    Column::Text(v) => Arc::new(StringArray::from(
                        v.iter()
                            .map(|s| (!s.is_empty()).then_some(s.as_str()))
                            .collect::<Vec<Option<&str>>>(),
                    )),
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
                    DataType::Float64 => {
                        let x = a
                            .as_any()
                            .downcast_ref::<Float64Array>()
                            .ok_or_else(|| bad("f64"))?;
                        Column::F64(
                            (0..x.len())
                                .map(|k| if x.is_null(k) { f64::NAN } else { x.value(k) })
                                .collect(),
                        )
                    }
                    DataType::Boolean => {
                        let b = a
                            .as_any()
                            .downcast_ref::<BooleanArray>()
                            .ok_or_else(|| bad("bool"))?;
                        Column::Bool(
                            (0..b.len())
                                .map(|k| (!b.is_null(k)).then(|| b.value(k)))
                                .collect(),
                        )
                    }
                    DataType::Utf8 => {
                        let s = a
                            .as_any()
                            .downcast_ref::<StringArray>()
                            .ok_or_else(|| bad("text"))?;
                        Column::Text(
                            (0..s.len())
                                .map(|k| {
                                    if s.is_null(k) {
                                        String::new()
                                    } else {
                                        s.value(k).to_string()
                                    }
                                })
                                .collect(),
                        )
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

/// Write `table` as `<stem>.csv` and/or `<stem>.parquet` into `out`.
pub fn write_table(
    out: &std::path::Path,
    stem: &str,
    table: &Table,
    csv: bool,
    parquet: bool,
) -> Result<(), crate::StoreError> {
    if csv {
        crate::atomic_write(&out.join(format!("{stem}.csv")), table.to_csv().as_bytes())?;
    }
    if parquet {
        let p = out.join(format!("{stem}.parquet"));
        let bytes = table
            .to_parquet()
            .map_err(|e| crate::StoreError::parquet(&p, e))?;
        crate::atomic_write(&p, &bytes)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_always_read_as_floats_and_round_trip_exactly() {
        let f = |x: f64| CsvFloat(x).to_string();
        assert_eq!(f(0.0), "0.0");
        assert_eq!(f(-0.0), "-0.0");
        assert_eq!(f(8.0), "8.0");
        assert_eq!(f(-3.0), "-3.0");
        assert_eq!(f(0.1), "0.1");
        assert_eq!(f(1e300), format!("{}.0", 1e300));
        assert_eq!(f(f64::NAN), "");
        assert_eq!(f(f64::INFINITY), "inf");
        assert_eq!(f(f64::NEG_INFINITY), "-inf");
        for x in [
            0.1,
            1.0 / 3.0,
            -2.5e-300,
            f64::MIN_POSITIVE,
            f64::MAX,
            123456789.0,
            std::f64::consts::PI,
            5e-324,
        ] {
            let s = f(x);
            assert!(s.contains(['.', 'e']), "{s}");
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
    }

    #[test]
    fn missing_values_are_empty_cells_and_parquet_nulls() {
        let mut t = Table::default();
        t.push("x", Column::F64(vec![1.0, f64::NAN]));
        t.push("b", Column::Bool(vec![Some(false), None]));
        assert_eq!(t.to_csv(), "x,b\n1.0,false\n,\n");
        let bytes = t.to_parquet().unwrap();
        use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
        let batch = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes.clone()))
            .unwrap()
            .build()
            .unwrap()
            .next()
            .unwrap()
            .unwrap();
        assert_eq!(batch.column(0).null_count(), 1);
        assert_eq!(batch.column(1).null_count(), 1);
        let back = Table::from_parquet(bytes).unwrap();
        match back.column("x") {
            Some(Column::F64(v)) => assert!(v[0] == 1.0 && v[1].is_nan()),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            back.column("b"),
            Some(&Column::Bool(vec![Some(false), None]))
        );
    }

    #[test]
    fn csv_and_parquet_round_trip() {
        let mut t = Table::default();
        t.push("t_s", Column::F64(vec![0.0, 0.1, 1.0 / 3.0]));
        t.push(
            "flag",
            Column::Bool(vec![Some(true), Some(false), Some(true)]),
        );
        t.push(
            "name",
            Column::Text(vec!["a".into(), "b,c".into(), "d\"e".into()]),
        );
        assert_eq!(
            t.to_csv(),
            "t_s,flag,name\n0.0,true,a\n0.1,false,\"b,c\"\n0.3333333333333333,true,\"d\"\"e\"\n"
        );
        t.push("n", Column::I64(vec![Some(-3), None, Some(i64::MAX)]));
        assert!(t
            .to_csv()
            .starts_with("t_s,flag,name,n\n0.0,true,a,-3\n0.1,false,\"b,c\",\n"));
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
