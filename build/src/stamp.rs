//! When and from what the FMU was generated, taken from the source, never from the clock, so
//! that two builds of one commit give the same bytes: `SOURCE_DATE_EPOCH` if it is set (the
//! reproducible-builds convention), else the commit time of `HEAD`. It goes into the packaged
//! modelDescription (`generationDateAndTime`, `generationTool` with the commit) and into the
//! zip entries' timestamps.
//!
//! The checked-in `modelDescription/modelDescription.xml` and the GUID (a hash of it) carry
//! neither, so the GUID changes with the interface only, not with every commit.

use std::path::Path;
use std::process::Command;

/// The generation stamp of one build.
#[derive(Clone, Debug, PartialEq)]
pub struct Stamp {
    /// Seconds since 1970-01-01 UTC.
    pub epoch: i64,
    /// The abbreviated commit, with `+modified` when tracked files differ from it.
    pub commit: Option<String>,
}

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

impl Stamp {
    /// The stamp of the checkout at `root`. Without `SOURCE_DATE_EPOCH` and without git
    /// history there is no date to take: that is an error, not the clock.
    pub fn of(root: &Path) -> Result<Self, String> {
        let commit = git(root, &["rev-parse", "--short=12", "HEAD"]).map(|c| {
            let modified = git(root, &["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if modified {
                format!("{c}+modified")
            } else {
                c
            }
        });
        let epoch = match std::env::var("SOURCE_DATE_EPOCH") {
            Ok(s) => s
                .trim()
                .parse()
                .map_err(|_| format!("SOURCE_DATE_EPOCH={s:?} is not a number of seconds"))?,
            Err(_) => git(root, &["log", "-1", "--format=%ct", "HEAD"])
                .and_then(|s| s.parse().ok())
                .ok_or(
                    "no commit time (not a git checkout) and SOURCE_DATE_EPOCH is not set: set it to the release's date (seconds since 1970)",
                )?,
        };
        if !(315_532_800..=4_102_444_799).contains(&epoch) {
            return Err(format!(
                "SOURCE_DATE_EPOCH={epoch} lies outside 1980..2099, which a zip file cannot date"
            ));
        }
        Ok(Stamp { epoch, commit })
    }

    /// The UTC date and time: (year, month, day, hour, minute, second).
    pub fn civil(&self) -> (i64, u32, u32, u32, u32, u32) {
        let days = self.epoch.div_euclid(86_400);
        let secs = self.epoch.rem_euclid(86_400) as u32;
        // Days to civil date (the proleptic Gregorian calendar), after H. Hinnant's algorithm.
        let z = days + 719_468;
        let era = z.div_euclid(146_097);
        let doe = z.rem_euclid(146_097);
        let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
        let mp = (5 * doy + 2) / 153;
        let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
        let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
        let year = yoe + era * 400 + i64::from(month <= 2);
        (year, month, day, secs / 3600, secs / 60 % 60, secs % 60)
    }

    /// `generationDateAndTime`: xs:dateTime in UTC.
    pub fn date_time(&self) -> String {
        let (y, mo, d, h, mi, s) = self.civil();
        format!("{y:04}-{mo:02}-{d:02}T{h:02}:{mi:02}:{s:02}Z")
    }

    /// The zip entries' date: the same instant (the zip format's two-second resolution).
    pub fn zip_time(&self) -> Result<zip::DateTime, String> {
        crate::archive::zip_time(self.civil())
    }

    /// `generationTool`: the crate and version, and the commit.
    pub fn tool(&self) -> String {
        let base = format!("de-actuator {}", de_actuator::model_description::VERSION);
        match &self.commit {
            Some(c) => format!("{base} (commit {c})"),
            None => base,
        }
    }

    /// The modelDescription as packaged: the checked-in one with the generation attributes
    /// of this stamp.
    pub fn apply(&self, xml: &str) -> Result<String, String> {
        let old = format!(
            " generationTool=\"de-actuator {}\"",
            de_actuator::model_description::VERSION
        );
        if xml.matches(&old).count() != 1 {
            return Err(format!("the modelDescription has no single{old}"));
        }
        let new = format!(
            " generationTool=\"{}\" generationDateAndTime=\"{}\"",
            de_actuator::model_description::xml_escape(&self.tool()),
            self.date_time()
        );
        Ok(xml.replacen(&old, &new, 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates() {
        let at = |epoch| Stamp {
            epoch,
            commit: None,
        };
        assert_eq!(at(0).date_time(), "1970-01-01T00:00:00Z");
        // `date -u -d @951782400` = 2000-02-29 00:00:00 (a leap day of a century leap year).
        assert_eq!(at(951_782_400).date_time(), "2000-02-29T00:00:00Z");
        // `date -u -d @1781568000` = 2026-06-16 00:00:00; one second before it.
        assert_eq!(at(1_781_567_999).date_time(), "2026-06-15T23:59:59Z");
        assert_eq!(at(4_102_444_799).date_time(), "2099-12-31T23:59:59Z");
    }

    #[test]
    fn apply_stamps_the_model_description() {
        let s = Stamp {
            epoch: 951_782_400,
            commit: Some("0123456789ab".into()),
        };
        let xml = de_actuator::model_description::xml();
        let x = s.apply(&xml).unwrap();
        assert!(x.contains(" generationDateAndTime=\"2000-02-29T00:00:00Z\""));
        assert!(x.contains("(commit 0123456789ab)\""));
        assert!(x.contains(&format!(
            "guid=\"{}\"",
            de_actuator::model_description::guid()
        )));
        assert_eq!(s.apply(&x).unwrap_err(), s.apply("").unwrap_err());
    }
}
