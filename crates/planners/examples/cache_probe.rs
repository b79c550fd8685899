//! Probe of the caches this process gets (not part of the library): a chase of dependent
//! loads through a random cycle of cache lines over buffers of several sizes, in nanoseconds
//! per load of the thread's CPU time. `cache_probe [rounds] [KiB ...]` (default 3 rounds of
//! 256, 512, 768, 1024, 2048 and 4096 KiB).
//!
//! On the shared VM the L2 cache this thread gets is at times about half of its 1 MiB: then
//! the 768 KiB chase takes about as long as the 1 MiB one (L3 hits), and Dijkstra at 1024²,
//! whose working set lies between the two, is about 1.6 times slower (docs/benchmarks.md,
//! "Big maps"). Run it beside `benches/big_map.py` to tell which state a run saw.
use roughplan_terrain::mem;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let rounds: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3);
    let mut sizes: Vec<usize> = args.iter().skip(2).filter_map(|s| s.parse().ok()).collect();
    if sizes.is_empty() {
        sizes = vec![256, 512, 768, 1024, 2048, 4096];
    }
    for round in 0..rounds {
        let line: Vec<String> = sizes
            .iter()
            .map(|&kib| format!("{kib} KiB {:.1}", chase_ns(kib)))
            .collect();
        println!("round {round}: ns per load: {}", line.join(", "));
    }
}

/// Nanoseconds of CPU time per load of a chase through `kib` KiB, a quarter of the loads to
/// warm up first. Buffers of 4 MiB and more are advised onto 2 MiB pages (see `mem`); the
/// smaller ones span at most 1024 small pages, which the second-level TLB holds.
fn chase_ns(kib: usize) -> f64 {
    const LINE: usize = 8; // u64s per 64-byte line
    let lines = (kib * 1024 / 64).max(2);
    let mut next = mem::filled_vec(lines * LINE, 0u64);
    // A random cyclic order of the lines (Sattolo's shuffle), by a fixed xorshift.
    let mut order: Vec<usize> = (0..lines).collect();
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    for i in (1..lines).rev() {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        order.swap(i, (s % i as u64) as usize);
    }
    for w in 0..lines {
        next[order[w] * LINE] = (order[(w + 1) % lines] * LINE) as u64;
    }
    let steps = 2_000_000;
    let mut j = 0usize;
    for _ in 0..steps / 4 {
        j = next[j] as usize;
    }
    let t = cpu_seconds();
    for _ in 0..steps {
        j = next[j] as usize;
    }
    let ns = (cpu_seconds() - t) / steps as f64 * 1e9;
    std::hint::black_box(j);
    ns
}

/// The calling thread's time on a CPU (Linux: /proc/thread-self/schedstat, nanoseconds; 0
/// elsewhere).
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}
