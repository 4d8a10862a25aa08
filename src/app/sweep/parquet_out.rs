//! The sweep's table as Parquet, through the `parquet` crate's arrow writer (no compression
//! codecs are built in; the pages are stored plain).
//!
//! Column types follow [`Kind`]: Int64, Float64, Boolean or Utf8, all nullable (a point that
//! is not done has empty summary cells).

use super::table::{Kind, Table};
use arrow_array::{ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use std::path::Path;
use std::sync::Arc;

/// The table as one arrow record batch.
pub fn batch(t: &Table) -> Result<RecordBatch, String> {
    let mut fields = Vec::new();
    let mut arrays: Vec<ArrayRef> = Vec::new();
    for c in &t.columns {
        let kind = c.kind();
        let (dt, a): (DataType, ArrayRef) = match kind {
            Kind::Int => (
                DataType::Int64,
                Arc::new(c.cells.iter().map(|v| v.as_i64()).collect::<Int64Array>()),
            ),
            Kind::Float => (
                DataType::Float64,
                Arc::new(c.cells.iter().map(|v| v.as_f64()).collect::<Float64Array>()),
            ),
            Kind::Bool => (
                DataType::Boolean,
                Arc::new(
                    c.cells
                        .iter()
                        .map(|v| v.as_bool())
                        .collect::<BooleanArray>(),
                ),
            ),
            Kind::Text => (
                DataType::Utf8,
                Arc::new(
                    (0..c.cells.len())
                        .map(|r| (!c.cells[r].is_null()).then(|| c.text(r, kind)))
                        .collect::<StringArray>(),
                ),
            ),
        };
        fields.push(Field::new(&c.name, dt, true));
        arrays.push(a);
    }
    RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays).map_err(|e| e.to_string())
}

/// Writes the table to a Parquet file.
pub fn write(t: &Table, path: &Path) -> Result<(), String> {
    let fail = |e: String| format!("cannot write {}: {e}", path.display());
    let b = batch(t).map_err(fail)?;
    let f = std::fs::File::create(path).map_err(|e| fail(e.to_string()))?;
    let mut w = ArrowWriter::try_new(f, b.schema(), None).map_err(|e| fail(e.to_string()))?;
    w.write(&b).map_err(|e| fail(e.to_string()))?;
    w.close().map_err(|e| fail(e.to_string()))?;
    Ok(())
}
