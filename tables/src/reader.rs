//! A minimal reader of the postcard wire format, used to decode the large
//! surrogate payload directly into an existing table (no table-sized value
//! on the stack: flight stacks are a few kilobytes to tens of kilobytes).
//! It reads exactly the layout of `tables/README.md`; the canonical-encoding
//! check of [`decode_into`](crate::decode_into) re-encodes the result with
//! postcard itself, so any disagreement between the two is rejected.

use crate::error::TableError;

/// A cursor over payload bytes; every failure is `PayloadMalformed`.
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
    position: usize,
}

const MALFORMED: TableError = TableError::PayloadMalformed;

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Reader<'a> {
        Reader { bytes, position: 0 }
    }

    fn take(&mut self, len: usize) -> Result<&'a [u8], TableError> {
        let end = self.position.checked_add(len).ok_or(MALFORMED)?;
        let slice = self.bytes.get(self.position..end).ok_or(MALFORMED)?;
        self.position = end;
        Ok(slice)
    }

    pub fn u8(&mut self) -> Result<u8, TableError> {
        let [byte] = self.take(1)? else {
            return Err(MALFORMED);
        };
        Ok(*byte)
    }

    /// Unsigned LEB128 of at most `max_bytes` bytes whose value fits `limit`.
    fn varint(&mut self, max_bytes: u32, limit: u64) -> Result<u64, TableError> {
        let mut value = 0u64;
        for index in 0..max_bytes {
            let byte = self.u8()?;
            value |= u64::from(byte & 0x7F) << (7 * index);
            if byte & 0x80 == 0 {
                return if value <= limit {
                    Ok(value)
                } else {
                    Err(MALFORMED)
                };
            }
        }
        Err(MALFORMED)
    }

    pub fn u16(&mut self) -> Result<u16, TableError> {
        u16::try_from(self.varint(3, u64::from(u16::MAX))?).map_err(|_| MALFORMED)
    }

    pub fn u32(&mut self) -> Result<u32, TableError> {
        u32::try_from(self.varint(5, u64::from(u32::MAX))?).map_err(|_| MALFORMED)
    }

    /// A sequence length or enum tag (postcard: varint `usize` / `u32`).
    pub fn length(&mut self) -> Result<usize, TableError> {
        usize::try_from(self.u32()?).map_err(|_| MALFORMED)
    }

    pub fn f32(&mut self) -> Result<f32, TableError> {
        let mut bytes = [0u8; 4];
        crate::copy_bytes(&mut bytes, self.take(4)?);
        Ok(f32::from_le_bytes(bytes))
    }

    pub fn string<const N: usize>(&mut self) -> Result<heapless::String<N>, TableError> {
        let len = self.length()?;
        let text = core::str::from_utf8(self.take(len)?).map_err(|_| MALFORMED)?;
        heapless::String::try_from(text).map_err(|_| MALFORMED)
    }

    pub fn bytes(&mut self, len: usize) -> Result<&'a [u8], TableError> {
        self.take(len)
    }

    /// Bytes read so far.
    pub fn position(&self) -> usize {
        self.position
    }
}
