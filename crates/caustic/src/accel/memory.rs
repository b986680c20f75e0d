//! Large BVH arrays on transparent huge pages. Incoherent rays touch nodes and triangles all
//! over tens of megabytes, so with 4 KiB pages nearly every cache miss is also a TLB miss
//! (doubly expensive under virtualisation); Embree's allocator has the same option.

/// Arrays smaller than this stay as they are.
const MIN_BYTES: usize = 4 << 20;

/// Moves `v` into a fresh allocation that the kernel is asked to back with huge pages
/// (Linux; elsewhere, or if the kernel declines, this is an ordinary copy).
pub fn with_huge_pages<T: Copy>(v: Vec<T>) -> Vec<T> {
    if std::mem::size_of_val(v.as_slice()) < MIN_BYTES || !HUGE_PAGES {
        return v;
    }
    let mut h = huge_vec(v.len());
    h.extend_from_slice(&v);
    h
}

/// An empty vector with room for `capacity` elements, on huge pages where possible.
pub fn huge_vec<T>(capacity: usize) -> Vec<T> {
    let v = Vec::with_capacity(capacity);
    let bytes = capacity.saturating_mul(std::mem::size_of::<T>());
    if bytes >= MIN_BYTES && HUGE_PAGES {
        // Advise before the first touch, so that page faults allocate huge pages directly.
        advise_huge_pages(v.as_ptr() as usize, bytes);
    }
    v
}

const HUGE_PAGES: bool = cfg!(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")));

#[cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]
fn advise_huge_pages(addr: usize, bytes: usize) {
    use std::ffi::{c_int, c_void};
    const MADV_HUGEPAGE: c_int = 14;
    const PAGE: usize = 4096;
    extern "C" {
        fn madvise(addr: *mut c_void, length: usize, advice: c_int) -> c_int;
    }
    let start = (addr + PAGE - 1) & !(PAGE - 1);
    let end = (addr + bytes) & !(PAGE - 1);
    if end > start {
        // SAFETY: [start, end) lies inside an allocation we own; MADV_HUGEPAGE only changes
        // how the kernel backs those pages, never their contents, and failure is harmless.
        unsafe {
            madvise(start as *mut c_void, end - start, MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64"))))]
fn advise_huge_pages(_addr: usize, _bytes: usize) {}

#[cfg(test)]
mod tests {
    #[test]
    fn contents_survive() {
        let v: Vec<u64> = (0..(1 << 20)).collect();
        let h = super::with_huge_pages(v.clone());
        assert_eq!(v, h);
        let mut e = super::huge_vec::<u64>(1 << 20);
        e.extend_from_slice(&v);
        assert_eq!(v, e);
    }
}
