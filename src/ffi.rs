//! What the FMI 2.0 and FMI 3.0 faces share at the C boundary: C arrays as slices, the text of
//! a log message, and the text of a caught panic.

use std::ffi::CString;

/// No C array passed to the FMU can be this long: a count above it is refused.
pub fn too_long<T>(n: usize) -> bool {
    n > isize::MAX as usize / std::mem::size_of::<T>().max(1)
}

/// A slice from a C array, or None when the array is NULL but n > 0, or n is impossibly large.
///
/// # Safety
/// A non-NULL `p` points to `n` valid elements that outlive `'a`.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || too_long::<T>(n) {
        None
    } else {
        // SAFETY: the importer passes an array of n elements.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// As [`slice()`], mutable.
///
/// # Safety
/// A non-NULL `p` points to `n` valid elements that outlive `'a`, used by nothing else.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() || too_long::<T>(n) {
        None
    } else {
        // SAFETY: the importer passes an array of n elements.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The text handed to a logger: "\[label\] message", NULs dropped. With `printf_format` (FMI
/// 2.0, whose message is a printf format with `#r12#` variable references) '%' is written
/// '%%' and '#' is written '##'; FMI 3.0 messages are plain text.
pub fn log_text(label: &[u8], msg: &str, printf_format: bool) -> CString {
    let text = if label.is_empty() {
        msg.to_string()
    } else {
        format!("[{}] {msg}", String::from_utf8_lossy(label))
    };
    let text = if printf_format {
        text.replace('%', "%%").replace('#', "##")
    } else {
        text
    };
    CString::new(text.replace('\0', " ")).unwrap_or_default()
}

/// The message of a caught panic.
pub fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_text_escapes_only_printf_formats() {
        assert_eq!(
            log_text(b"a#", "50% #r1#", true).to_bytes(),
            b"[a##] 50%% ##r1##"
        );
        assert_eq!(log_text(b"", "50% #\0", false).to_bytes(), b"50% # ");
    }
}
