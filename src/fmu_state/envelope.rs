//! The serialized envelope of an FMU state, the same for every face:
//!
//! ```text
//! magic "DEActFMU" (8 bytes) | format version u32 | interface u8 | GUID length u16 | GUID
//! | payload length u64 | payload (postcard of the engine's `Saved`) | CRC-32 of everything
//! before it, u32
//! ```
//!
//! all little-endian; interface 0 is FMI 2.0 Co-Simulation, 1 is FMI 2.0 Model Exchange, 2 is
//! FMI 3.0 Co-Simulation and 3 is FMI 3.0 Model Exchange (each face's [`Identity`]); the FMI
//! 3.0 face carries its instantiationToken where the GUID stands.
//! The payload is postcard 1.x, whose wire format has a written, stable specification
//! (`https://postcard.jamesmunns.com/wire-format`): floats as their 8 exact little-endian
//! bytes, integers above 8 bits as LEB128 varints (zigzag for signed ones), `bool` and
//! `Option` tags as one byte 0 or 1, sequence lengths as varints. Format version 1 had a
//! bincode 1.3 payload (fixed-width integers) and no interface byte; it is refused by name.
//! Decoding checks each field in that order and names the first that is wrong; the decoded
//! values are then checked by the engine ([`Saved::into_model`]) and against the face's call
//! states ([`super::restore_check`]) before anything is built.
//!
//! The library serves two models, DEActuator and DEController, with the same envelope: the
//! GUID field tells them apart (each model's GUID, or FMI 3.0 instantiationToken, is its own),
//! and a state of one given to the other is refused by name ([`StateError::Model`]) before
//! its payload is read. The controller's payload is its own type (`ControllerSaved`, in the
//! controller's module), postcard like the plant's; [`seal`] takes either.

use super::{StateError, This};
use crate::engine::saved::Saved;
use crate::engine::Interface;
use serde::{de::DeserializeOwned, Serialize};

pub const MAGIC: &[u8; 8] = b"DEActFMU";
/// 2: stop time and interface added, payload in postcard (1 was the first release, bincode).
pub const FORMAT_VERSION: u32 = 2;
/// Largest payload accepted: far above any real state (a few kB), far below harm.
const MAX_PAYLOAD: u64 = 1 << 20;

/// Who seals and opens a state: the face and its interface bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Identity {
    /// The face, for messages: "FMI 2.0".
    pub face: &'static str,
    /// The interface byte of a Co-Simulation instance.
    pub co_simulation: u8,
    /// The interface byte of a Model Exchange instance.
    pub model_exchange: u8,
}

impl Identity {
    /// The identity of face `face` with interface bytes `co_simulation` and `model_exchange`.
    pub const fn new(face: &'static str, co_simulation: u8, model_exchange: u8) -> Self {
        Identity {
            face,
            co_simulation,
            model_exchange,
        }
    }

    /// The interface byte of an instance of `i`.
    pub fn code(&self, i: Interface) -> u8 {
        match i {
            Interface::CoSimulation => self.co_simulation,
            Interface::ModelExchange => self.model_exchange,
        }
    }

    /// How a message names an instance of `i` of this face.
    pub fn this(&self, i: Interface) -> This {
        This {
            face: self.face,
            interface: i,
        }
    }
}

/// What a restoring instance expects of an envelope besides its interface byte: its FMU's
/// GUID (FMI 3.0: instantiationToken) and the model it runs, and how to tell which of this
/// library's models a saved GUID belongs to.
#[derive(Clone, Copy, Debug)]
pub struct Expected {
    /// The GUID (or instantiationToken) the restoring FMU's states carry.
    pub guid: &'static str,
    /// The model the restoring instance runs: "DEActuator", "DEController".
    pub model: &'static str,
    /// The model of this library whose GUID or token is the argument, if any.
    pub model_of: fn(&[u8]) -> Option<&'static str>,
}

impl Expected {
    /// The error for a saved GUID that names another model of this library, if it does.
    fn other_model(&self, saved_guid: &[u8]) -> Option<StateError> {
        (self.model_of)(saved_guid)
            .filter(|&m| m != self.model)
            .map(|saved| StateError::Model {
                saved,
                this: self.model,
            })
    }
}

/// What an interface byte names, for messages.
pub fn interface_description(code: u8) -> String {
    match code {
        0 => "an FMI 2.0 Co-Simulation instance".into(),
        1 => "an FMI 2.0 Model Exchange instance".into(),
        2 => "an FMI 3.0 Co-Simulation instance".into(),
        3 => "an FMI 3.0 Model Exchange instance".into(),
        n => format!("an unknown interface (code {n})"),
    }
}

/// Encodes a payload (format version 2: postcard).
pub fn encode_payload<T: Serialize>(saved: &T) -> Result<Vec<u8>, StateError> {
    postcard::to_allocvec(saved).map_err(StateError::Encode)
}

/// Decodes a payload (format version 2: postcard), which must be used up exactly. The
/// payload is at most `MAX_PAYLOAD` bytes and postcard never reserves more elements than the
/// remaining bytes could hold, so a corrupt length cannot make it allocate much.
pub fn decode_payload<T: DeserializeOwned>(payload: &[u8]) -> Result<T, StateError> {
    let (saved, rest) = postcard::take_from_bytes::<T>(payload).map_err(StateError::Decode)?;
    if !rest.is_empty() {
        return Err(StateError::DecodeTrailing(rest.len()));
    }
    Ok(saved)
}

/// Checks the envelope's format version: only this FMU's is read, and an older or newer one
/// is refused with both versions named.
fn check_version(version: u32) -> Result<(), StateError> {
    match version {
        FORMAT_VERSION => Ok(()),
        v => Err(StateError::Version(v)),
    }
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320): detects every single-bit flip and
/// every burst up to 32 bits.
pub fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    };
    let mut c = !0u32;
    for &b in bytes {
        c = TABLE[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
    }
    !c
}

/// The envelope of the content of a state (the plant's [`Saved`], DEController's), for
/// interface byte `interface`, tagged with the GUID (or instantiationToken) `guid` of the
/// model that saves it.
pub fn seal<T: Serialize>(interface: u8, content: &T, guid: &str) -> Result<Vec<u8>, StateError> {
    let payload = encode_payload(content)?;
    Ok(seal_payload(interface, &payload, guid))
}

/// The envelope of an encoded payload, for interface byte `interface`, tagged with `guid`.
pub fn seal_payload(interface: u8, payload: &[u8], guid: &str) -> Vec<u8> {
    let g = guid.as_bytes();
    let mut out = Vec::with_capacity(8 + 4 + 1 + 2 + g.len() + 8 + payload.len() + 4);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.push(interface);
    out.extend_from_slice(&(g.len() as u16).to_le_bytes());
    out.extend_from_slice(g);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Reads `n` bytes at `*at`, or says that the buffer is truncated there.
fn take<'a>(
    bytes: &'a [u8],
    at: &mut usize,
    n: usize,
    what: &'static str,
) -> Result<&'a [u8], StateError> {
    let end = at
        .checked_add(n)
        .filter(|&e| e <= bytes.len())
        .ok_or(StateError::Truncated {
            len: bytes.len(),
            what,
            from: *at,
            to: at.saturating_add(n),
        })?;
    let s = &bytes[*at..end];
    *at = end;
    Ok(s)
}

/// Checks the envelope against the interface byte of `this` (of face `id`) and `guid`, and
/// decodes its payload as the plant's. Nothing outside is touched.
pub fn open(
    bytes: &[u8],
    expected: &Expected,
    id: &Identity,
    this: Interface,
) -> Result<Saved, StateError> {
    decode_payload(open_payload(bytes, expected, id, this)?)
}

/// The GUID of an envelope whose interface byte ends at `at`, if the bytes hold it.
fn peek_guid(bytes: &[u8], at: usize) -> Option<&[u8]> {
    let mut at = at;
    let glen = u16::from_le_bytes(
        take(bytes, &mut at, 2, "GUID length")
            .ok()?
            .try_into()
            .ok()?,
    );
    take(bytes, &mut at, glen as usize, "GUID").ok()
}

/// Checks the envelope against the interface byte of `this` (of face `id`) and what the
/// restoring instance expects, and returns its payload, not yet decoded. A GUID of another
/// model of this library is refused by the models' names, also when the interface byte
/// differs. Nothing outside is touched.
pub fn open_payload<'a>(
    bytes: &'a [u8],
    expected: &Expected,
    id: &Identity,
    this: Interface,
) -> Result<&'a [u8], StateError> {
    let mut at = 0;
    if take(bytes, &mut at, 8, "magic number")? != MAGIC {
        return Err(StateError::Magic);
    }
    let version = u32::from_le_bytes(
        take(bytes, &mut at, 4, "format version")?
            .try_into()
            .unwrap_or_default(),
    );
    check_version(version)?;
    let iface = take(bytes, &mut at, 1, "interface")?[0];
    if iface != id.code(this) {
        if let Some(e) = peek_guid(bytes, at).and_then(|g| expected.other_model(g)) {
            return Err(e);
        }
        return Err(StateError::Interface {
            saved: iface,
            this: id.this(this),
        });
    }
    let glen = u16::from_le_bytes(
        take(bytes, &mut at, 2, "GUID length")?
            .try_into()
            .unwrap_or_default(),
    );
    let g = take(bytes, &mut at, glen as usize, "GUID")?;
    if g != expected.guid.as_bytes() {
        if let Some(e) = expected.other_model(g) {
            return Err(e);
        }
        return Err(StateError::Guid {
            saved: String::from_utf8_lossy(g).into_owned(),
            this: expected.guid,
        });
    }
    let plen = u64::from_le_bytes(
        take(bytes, &mut at, 8, "payload length")?
            .try_into()
            .unwrap_or_default(),
    );
    if plen > MAX_PAYLOAD {
        return Err(StateError::PayloadTooLong {
            len: plen,
            max: MAX_PAYLOAD,
        });
    }
    let payload = take(bytes, &mut at, plen as usize, "payload")?;
    let body_end = at;
    let crc = u32::from_le_bytes(
        take(bytes, &mut at, 4, "checksum")?
            .try_into()
            .unwrap_or_default(),
    );
    if at != bytes.len() {
        return Err(StateError::Trailing {
            len: bytes.len(),
            end: at,
        });
    }
    let computed = crc32(&bytes[..body_end]);
    if crc != computed {
        return Err(StateError::Checksum {
            stored: crc,
            computed,
        });
    }
    Ok(payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }
}
