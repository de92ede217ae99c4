//! Writing and reading the zip archives (the FMUs and the SSP), reproducibly: the entries in a
//! fixed order (`modelDescription.xml` first, then by name), each with the timestamp it is given (the
//! build's stamp, never the clock) and fixed permissions, deflated.

use std::io::{Read, Write};
use std::path::Path;
use zip::write::SimpleFileOptions;

/// One file of the archive.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    pub name: String,
    pub data: Vec<u8>,
    pub time: zip::DateTime,
}

/// The zip timestamp of a UTC date and time (two-second resolution, 1980..2107).
pub fn zip_time(civil: (i64, u32, u32, u32, u32, u32)) -> Result<zip::DateTime, String> {
    let (y, mo, d, h, mi, s) = civil;
    let year = u16::try_from(y).map_err(|_| format!("year {y} out of range"))?;
    zip::DateTime::from_date_and_time(year, mo as u8, d as u8, h as u8, mi as u8, s as u8)
        .map_err(|_| format!("{y}-{mo}-{d} {h}:{mi}:{s} cannot be a zip timestamp"))
}

/// Writes the entries to `out` (through a temporary file, so that `out` is never half made).
pub fn write(out: &Path, entries: &[Entry]) -> Result<(), String> {
    let mut sorted: Vec<&Entry> = entries.iter().collect();
    sorted.sort_by(|a, b| {
        (a.name != "modelDescription.xml", &a.name)
            .cmp(&(b.name != "modelDescription.xml", &b.name))
    });
    if let Some(w) = sorted.windows(2).find(|w| w[0].name == w[1].name) {
        return Err(format!("two entries named {}", w[0].name));
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("");
    let tmp = out.with_extension(format!("{ext}.partial"));
    let file = std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    for e in sorted {
        let opts = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(e.time)
            .unix_permissions(0o644);
        zip.start_file(e.name.as_str(), opts)
            .map_err(|err| format!("{}: {err}", e.name))?;
        zip.write_all(&e.data)
            .map_err(|err| format!("{}: {err}", e.name))?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    std::fs::rename(&tmp, out).map_err(|e| format!("{}: {e}", out.display()))
}

/// Reads every file entry of the FMU at `path` (directories are skipped).
pub fn read(path: &Path) -> Result<Vec<Entry>, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| format!("{}: not an FMU (zip) file: {e}", path.display()))?;
    let mut entries = Vec::with_capacity(zip.len());
    for i in 0..zip.len() {
        let mut f = zip
            .by_index(i)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if f.is_dir() {
            continue;
        }
        let name = f
            .name()
            .map_err(|e| format!("{}: entry {i}: {e}", path.display()))?
            .to_string();
        let mut data = Vec::with_capacity(f.size() as usize);
        f.read_to_end(&mut data)
            .map_err(|e| format!("{}: {name}: {e}", path.display()))?;
        entries.push(Entry {
            name,
            data,
            time: f.last_modified().unwrap_or_default(),
        });
    }
    Ok(entries)
}
