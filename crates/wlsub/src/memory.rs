//! The memory budget of `wlsub refine`: what a refinement will hold at its peak, checked
//! before anything is allocated, against `--max-memory` or a share of the machine's memory.
//!
//! The peak of a run is the input table, the refined buffer and what coexists with it: for a
//! 2D curve the 2D copy of the input (the 3D table is freed before refining), the levels of
//! robust steps; for a net written with normals the level before the last (two ping-pong
//! buffers) or the normals; for a net written as CSV, whose last level is streamed a block of
//! rows at a time, the level before the last, the one before that or a block.
//! Writers stream from the refined buffer and add only their 64 KiB buffer.

use anyhow::{Result, bail};
use wlsub_core::SchemeError;
use wlsub_core::Window;
use wlsub_core::curve::refined_len;
use wlsub_core::surface::{net_rows_block_points, net_rows_buffer_points};

/// The budget when the machine's memory cannot be read: 4 GiB.
pub const FALLBACK_BUDGET: u64 = 4 << 30;

/// The budget of a run and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Budget {
    /// Bytes.
    pub bytes: u64,
    /// How it was chosen, for the refusal message.
    pub source: String,
}

/// Parses a byte count: an integer or decimal number with an optional binary suffix `K`, `M`,
/// `G`, `T` (powers of 1024; `KB`, `KiB` and lower case are the same), e.g. `4G`, `512M`,
/// `1.5G`, `1000000`.
pub fn parse_bytes(text: &str) -> Result<u64> {
    let bad = || {
        anyhow::anyhow!(
            "--max-memory takes a number of bytes with an optional K, M, G or T suffix (e.g. 4G or 512M), got {}",
            wlsub_core::error::quote(text)
        )
    };
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, suffix) = t.split_at(split);
    let shift = match suffix.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 10,
        "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        _ => return Err(bad()),
    };
    if number.is_empty() || number.starts_with('.') || number.ends_with('.') {
        return Err(bad());
    }
    let bytes = match number.split_once('.') {
        None => number
            .parse::<u64>()
            .ok()
            .and_then(|n| n.checked_mul(1u64 << shift)),
        Some((whole, frac)) => {
            if frac.contains('.') || frac.len() > 9 {
                return Err(bad());
            }
            let scale = 10u128.pow(frac.len() as u32);
            let whole = whole.parse::<u128>().ok();
            let frac = frac.parse::<u128>().ok();
            whole.zip(frac).and_then(|(w, f)| {
                let total = (w.checked_mul(scale)?.checked_add(f)?).checked_mul(1u128 << shift)?;
                u64::try_from(total / scale).ok()
            })
        }
    };
    match bytes {
        Some(0) => bail!("--max-memory must be more than 0 bytes"),
        Some(b) => Ok(b),
        None => bail!(
            "--max-memory {:?} is more than {} bytes",
            text.chars().take(40).collect::<String>(),
            u64::MAX
        ),
    }
}

/// A number of bytes with a readable size beside it: `2147483648 bytes (2.00 GiB)`.
pub fn describe_bytes(bytes: u128) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    // What a count past `u128::MAX` (hundreds of levels) saturates to.
    if bytes == u128::MAX {
        return "more than 10^38 bytes".to_owned();
    }
    if bytes < 1024 {
        return format!("{bytes} bytes");
    }
    // Past a thousand exbibytes the digits say nothing a power of ten does not.
    if bytes >= 10u128.pow(21) {
        return format!("about {:.1e} bytes", bytes as f64);
    }
    let mut value = bytes as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{bytes} bytes ({value:.2} {})", UNITS[unit])
}

/// The `kB` value of `key` in `/proc/meminfo`-style text, in bytes.
fn meminfo_bytes(text: &str, key: &str) -> Option<u64> {
    text.lines().find_map(|line| {
        let rest = line.strip_prefix(key)?.strip_prefix(':')?;
        let kb = rest.trim().strip_suffix("kB")?.trim().parse::<u64>().ok()?;
        kb.checked_mul(1024)
    })
}

/// The default budget from `/proc/meminfo`-style text: 3/4 of `MemAvailable`, else half of
/// `MemTotal`, else [`FALLBACK_BUDGET`].
pub fn budget_from_meminfo(text: Option<&str>) -> Budget {
    let text = text.unwrap_or("");
    if let Some(available) = meminfo_bytes(text, "MemAvailable") {
        Budget {
            bytes: available / 4 * 3,
            source: "3/4 of the available memory".to_owned(),
        }
    } else if let Some(total) = meminfo_bytes(text, "MemTotal") {
        Budget {
            bytes: total / 2,
            source: "half of the machine's memory".to_owned(),
        }
    } else {
        Budget {
            bytes: FALLBACK_BUDGET,
            source: "the default budget".to_owned(),
        }
    }
}

/// The budget of this run: `--max-memory`, else a share of the machine's memory; in both
/// cases no more than half the address space left under the process's limit (`ulimit -v`),
/// where there is one: past it an allocation fails however much memory the machine has.
pub fn budget(max_memory: Option<&str>) -> Result<Budget> {
    let chosen = match max_memory {
        Some(text) => Budget {
            bytes: parse_bytes(text)?,
            source: "--max-memory".to_owned(),
        },
        None => {
            let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
            budget_from_meminfo(meminfo.as_deref())
        }
    };
    let limits = std::fs::read_to_string("/proc/self/limits").ok();
    let status = std::fs::read_to_string("/proc/self/status").ok();
    Ok(within_address_space(
        chosen,
        limits.as_deref(),
        status.as_deref(),
    ))
}

/// `budget`, or half the address space left under the soft limit of `/proc/self/limits`-style
/// `limits` (the process using `VmSize` of `/proc/self/status`-style `status`) if that is less.
pub fn within_address_space(budget: Budget, limits: Option<&str>, status: Option<&str>) -> Budget {
    let Some(limit) = limits.and_then(address_space_limit) else {
        return budget;
    };
    let used = status.and_then(|s| meminfo_bytes(s, "VmSize")).unwrap_or(0);
    let room = limit.saturating_sub(used) / 2;
    if room < budget.bytes {
        Budget {
            bytes: room,
            source: ADDRESS_SPACE_SOURCE.to_owned(),
        }
    } else {
        budget
    }
}

/// The soft address-space limit in `/proc/self/limits`-style `limits`, in bytes (None when
/// unlimited or not there).
pub fn address_space_limit(limits: &str) -> Option<u64> {
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    line["Max address space".len()..]
        .split_whitespace()
        .next()?
        .parse::<u64>()
        .ok()
}

/// What the process's address-space limit makes a budget say of itself.
const ADDRESS_SPACE_SOURCE: &str =
    "half the address space left under the process's limit (ulimit -v)";

impl Budget {
    /// How a refusal against this budget can be lifted: `--max-memory`, or the process's
    /// address-space limit where that is what holds the budget down.
    pub fn raise_advice(&self) -> &'static str {
        if self.source == ADDRESS_SPACE_SOURCE {
            "raise the process's address-space limit (ulimit -v)"
        } else {
            "raise --max-memory"
        }
    }
}

/// OBJ files read whatever the budget, so that a small cage always gets the refusal that names
/// the bytes its refinement needs (`--max-memory 1` asks for it).
pub const ALWAYS_READ_OBJ: u64 = 1 << 20;

/// About what reading an OBJ file of `bytes` holds at its peak: the text (twice where it is
/// cleaned up) and what `tobj` parses from it (about 2.9× a 43 MB file, measured).
pub fn obj_read_need(bytes: u64) -> Need {
    Need {
        input: u128::from(bytes).saturating_mul(3),
        output: 0,
        working: 0,
    }
}

/// What a refinement holds at its peak, in bytes (saturating).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Need {
    /// The input as read.
    pub input: u128,
    /// The refined points (and normals, where written).
    pub output: u128,
    /// What coexists with them: copies, robust levels, the level before the last.
    pub working: u128,
}

impl Need {
    /// The total.
    pub fn total(&self) -> u128 {
        self.input
            .saturating_add(self.output)
            .saturating_add(self.working)
    }

    /// Refuses a need over the budget, with the bytes of each part.
    pub fn check(&self, budget: &Budget) -> Result<()> {
        if self.total() > budget.bytes as u128 {
            // Past 2⁶⁴ bytes no budget can be raised far enough.
            let advice = if self.total() > u128::from(u64::MAX) {
                "more than any machine can address; use fewer levels".to_owned()
            } else {
                format!("use fewer levels or {}", budget.raise_advice())
            };
            bail!(
                "this refinement needs {} of memory (input {}, output {}, working {}), more than the budget of {} ({}); {advice}",
                describe_bytes(self.total()),
                describe_bytes(self.input),
                describe_bytes(self.output),
                describe_bytes(self.working),
                describe_bytes(budget.bytes as u128),
                budget.source
            );
        }
        Ok(())
    }
}

/// The refined curve's shape: what [`curve_need`] needs to know.
#[derive(Clone, Copy, Debug)]
pub struct CurveShape {
    /// The scheme's window.
    pub window: Window,
    /// New points per coarse point.
    pub arity: usize,
    /// Input points.
    pub points: usize,
    /// Bytes held by the input table.
    pub table_bytes: usize,
    /// 2 or 3.
    pub dimension: usize,
    /// Closed or open.
    pub closed: bool,
    /// Refinement steps.
    pub levels: u32,
    /// Steps refitted robustly (one level at a time, the first ones).
    pub robust_steps: u32,
    /// Whether the curvature at every output point is written too (`--with curvature`).
    pub curvature: bool,
}

/// The bytes one robust level of `len` points holds beside its output: its per-point results,
/// collected before they are checked.
fn robust_bytes(len: u128, dimension: usize) -> u128 {
    let point = 8 * dimension as u128;
    let result = size_of::<std::result::Result<[f64; 3], SchemeError>>() as u128;
    len.saturating_mul(point + result)
}

/// What refining a curve holds: the input table, its 2D copy (2D curves), the levels of robust
/// steps, the output.
pub fn curve_need(s: &CurveShape) -> Need {
    let point = 8 * s.dimension as u128;
    let len = |levels| refined_len(s.window, s.arity, s.points, s.closed, levels);
    let output = len(s.levels).saturating_mul(point);
    let mut working = 0u128;
    for k in 1..=s.robust_steps.min(s.levels) {
        working = working.saturating_add(robust_bytes(len(k), s.dimension));
    }
    if s.curvature {
        working = working.saturating_add(len(s.levels).saturating_mul(8));
    }
    if s.dimension == 2 {
        // The 2D copy of the input (the table is freed before the output is made, so this
        // overstates the peak by the smaller of the two).
        working = working.saturating_add(len(0).saturating_mul(point));
    }
    Need {
        input: s.table_bytes as u128,
        output,
        working,
    }
}

/// The peak of refining a `rows × cols` net `levels` times. With `normals` (OBJ, JSON): the
/// table, the refined grid, and the level before it or the normals, whichever is larger.
/// Without (CSV, whose last level is streamed): the table, one block of the last level's rows
/// (the output held), and the level before the last with the larger of that block and the
/// level before that ([`wlsub_core::surface::net_rows_buffer_points`]).
pub fn net_need(
    window: Window,
    arity: usize,
    (rows, cols): (usize, usize),
    (wrap_u, wrap_v): (bool, bool),
    table_bytes: usize,
    levels: u32,
    normals: bool,
) -> Need {
    let grid = |levels| {
        refined_len(window, arity, rows, wrap_u, levels)
            .saturating_mul(refined_len(window, arity, cols, wrap_v, levels))
            .saturating_mul(24)
    };
    let out = grid(levels);
    let before = if levels >= 2 { grid(levels - 1) } else { 0 };
    // Normals are part of the output and come after the level before is freed.
    let (output, working) = if normals {
        (out.saturating_mul(2), before.saturating_sub(out))
    } else {
        let wrap = (wrap_u, wrap_v);
        let held = net_rows_buffer_points(window, arity, rows, cols, wrap, levels);
        let block = net_rows_block_points(window, arity, rows, cols, wrap, levels);
        let (held, block) = (held.saturating_mul(24), block.saturating_mul(24));
        (block, held.saturating_sub(block))
    };
    Need {
        input: table_bytes as u128,
        output,
        working,
    }
}

/// The peak resident memory of this process so far (`VmHWM` of `/proc/self/status`), in bytes.
pub fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    meminfo_bytes(&status, "VmHWM")
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use wlsub_core::WindowKind;

    #[test]
    fn an_address_space_limit_bounds_the_budget() {
        let machine = Budget {
            bytes: 12 << 30,
            source: "3/4 of the available memory".to_owned(),
        };
        let limits = |v: &str| {
            format!(
                "Limit                     Soft Limit           Hard Limit           Units     \n\
                 Max processes             95000                95000                processes \n\
                 Max address space         {v:<20} unlimited            bytes     \n"
            )
        };
        let status = "Name:\twlsub\nVmPeak:\t  300000 kB\nVmSize:\t  204800 kB\n";
        // 1 GiB under `ulimit -v`, 200 MiB of it mapped: half of the 824 MiB left.
        let b = within_address_space(machine.clone(), Some(&limits("1073741824")), Some(status));
        assert_eq!(b.bytes, (1073741824 - 204800 * 1024) / 2);
        assert!(b.source.contains("ulimit -v"), "{}", b.source);
        // What lifts a refusal is the limit, which --max-memory cannot raise.
        assert!(b.raise_advice().contains("ulimit -v"));
        assert_eq!(machine.raise_advice(), "raise --max-memory");
        let need = Need {
            input: 0,
            output: u128::from(u64::MAX) + 1,
            working: 0,
        };
        let e = need.check(&machine).expect_err("too much").to_string();
        assert!(
            e.ends_with("more than any machine can address; use fewer levels"),
            "{e}"
        );
        // No limit, a limit above the budget, or nothing to read: the budget as it was.
        for text in [
            Some(limits("unlimited")),
            Some(limits("1099511627776000")),
            None,
        ] {
            assert_eq!(
                within_address_space(machine.clone(), text.as_deref(), Some(status)),
                machine
            );
        }
    }

    #[test]
    fn sizes_parse_with_binary_suffixes() {
        let ok = |s: &str| parse_bytes(s).expect(s);
        assert_eq!(ok("1000000"), 1_000_000);
        assert_eq!(ok("4G"), 4 * 1024 * 1024 * 1024);
        assert_eq!(ok("512M"), 512 * 1024 * 1024);
        assert_eq!(ok("512mib"), 512 * 1024 * 1024);
        assert_eq!(ok("2k"), 2048);
        assert_eq!(ok("1.5G"), 3 * 512 * 1024 * 1024);
        assert_eq!(ok("1T"), 1 << 40);
        assert_eq!(ok("16777215T"), 16_777_215 << 40);
        assert!(parse_bytes("16777216T").is_err());
        for bad in [
            "",
            "G",
            "4X",
            "-1",
            "1.2.3",
            ".5G",
            "5.G",
            "0",
            "16777216.5T",
            "99999999999999999999",
        ] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_default_budget_is_a_share_of_the_machine() {
        let text = "MemTotal:       16000000 kB\nMemFree: 1 kB\nMemAvailable:    8000000 kB\n";
        assert_eq!(
            budget_from_meminfo(Some(text)).bytes,
            8_000_000 * 1024 / 4 * 3
        );
        assert_eq!(
            budget_from_meminfo(Some("MemTotal: 16000000 kB\n")).bytes,
            8_000_000 * 1024
        );
        assert_eq!(budget_from_meminfo(None).bytes, FALLBACK_BUDGET);
        assert_eq!(budget_from_meminfo(Some("garbage")).bytes, FALLBACK_BUDGET);
    }

    #[test]
    fn needs_count_input_output_and_what_coexists() {
        let odd = Window::new(WindowKind::Odd, 1).expect("window");
        // 2M 2D points, 3 levels: 16M points out; table 48 MB, copy 32 MB, output 256 MB.
        let shape = CurveShape {
            window: odd,
            arity: 2,
            points: 2_000_000,
            table_bytes: 48_000_000,
            dimension: 2,
            closed: false,
            levels: 3,
            robust_steps: 0,
            curvature: false,
        };
        let need = curve_need(&shape);
        assert_eq!(need.output, 256_000_000);
        assert_eq!(need.total(), 48_000_000 + 32_000_000 + 256_000_000);
        let three = curve_need(&CurveShape {
            dimension: 3,
            table_bytes: 48_000_000,
            ..shape
        });
        assert_eq!(three.total(), 48_000_000 + 384_000_000);
        // The curvature of the 16M points: 8 bytes each more.
        let with_curvature = curve_need(&CurveShape {
            curvature: true,
            ..shape
        });
        assert_eq!(with_curvature.total(), need.total() + 16_000_000 * 8);
        // A 64×64 net, 4 levels: 1024² points streamed in blocks of 32 rows, the level before
        // 512² held, and while it is made the level before that, 256².
        let csv = net_need(odd, 2, (64, 64), (false, false), 98_304, 4, false);
        assert_eq!(csv.output, 32 * 1024 * 24);
        assert_eq!(csv.total(), 98_304 + (512 * 512 + 256 * 256) * 24);
        // Two levels: the level before (128²) beside a block of 128 rows of 256.
        let csv = net_need(odd, 2, (64, 64), (false, false), 98_304, 2, false);
        assert_eq!(csv.output, 128 * 256 * 24);
        assert_eq!(csv.total(), 98_304 + (128 * 128 + 128 * 256) * 24);
        // No levels: the input rows are written as they are.
        assert_eq!(
            net_need(odd, 2, (64, 64), (false, false), 98_304, 0, false).total(),
            98_304
        );
        let obj = net_need(odd, 2, (64, 64), (false, false), 98_304, 4, true);
        assert_eq!(obj.output, 2 * 1024 * 1024 * 24);
        assert_eq!(obj.working, 0);
        for normals in [true, false] {
            assert!(
                net_need(odd, 2, (8, 8), (false, false), 0, 200, normals)
                    .check(&Budget {
                        bytes: u64::MAX,
                        source: String::new()
                    })
                    .is_err()
            );
        }
    }

    proptest! {
        #[test]
        fn any_size_text_parses_or_gives_one_line(text in ".{0,60}") {
            if let Err(e) = parse_bytes(&text) {
                let m = e.to_string();
                prop_assert!(!m.contains('\n') && m.len() < 300, "{m}");
            }
        }

        #[test]
        fn sizes_round_trip(n in 1u64..u64::MAX) {
            prop_assert_eq!(parse_bytes(&n.to_string()).ok(), Some(n));
        }
    }
}
