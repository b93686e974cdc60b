//! Two network namespaces joined by a veth pair: the car (`a`, 10.201.0.1) and the
//! workstation (`b`, 10.201.0.2) of the cross-machine tests and `gazeflow bench remote`.
//! Created and removed by the test; `create` says why when the kernel or the user may not.

use std::process::Command;

/// Address of side `a`.
pub const ADDR_A: &str = "10.201.0.1";
/// Address of side `b`.
pub const ADDR_B: &str = "10.201.0.2";

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("cannot run `ip`: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`ip {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// A pair of namespaces and the link between them; removed on drop.
pub struct NetPair {
    /// Namespace of side a.
    pub a: String,
    /// Namespace of side b.
    pub b: String,
    dev_a: String,
    dev_b: String,
}

impl NetPair {
    /// Creates the pair; `Err` says why namespaces cannot be made here.
    pub fn create(tag: u32) -> Result<Self, String> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            return Err("network namespaces need root".into());
        }
        let id = format!("{}{tag}", std::process::id() % 100_000);
        let pair = NetPair {
            a: format!("gzf{id}a"),
            b: format!("gzf{id}b"),
            dev_a: format!("gzv{id}a"),
            dev_b: format!("gzv{id}b"),
        };
        ip(&["netns", "add", &pair.a])?;
        ip(&["netns", "add", &pair.b])?;
        let setup = || -> Result<(), String> {
            ip(&[
                "link",
                "add",
                &pair.dev_a,
                "type",
                "veth",
                "peer",
                "name",
                &pair.dev_b,
            ])?;
            ip(&["link", "set", &pair.dev_a, "netns", &pair.a])?;
            ip(&["link", "set", &pair.dev_b, "netns", &pair.b])?;
            for (ns, dev, addr) in [
                (&pair.a, &pair.dev_a, ADDR_A),
                (&pair.b, &pair.dev_b, ADDR_B),
            ] {
                ip(&["-n", ns, "addr", "add", &format!("{addr}/24"), "dev", dev])?;
                ip(&["-n", ns, "link", "set", "lo", "up"])?;
                ip(&["-n", ns, "link", "set", dev, "up"])?;
            }
            Ok(())
        };
        setup()?;
        Ok(pair)
    }

    /// Cuts the link (both sides keep their addresses).
    pub fn link_down(&self) {
        let _ = ip(&["-n", &self.a, "link", "set", &self.dev_a, "down"]);
    }

    /// Restores the link.
    pub fn link_up(&self) {
        let _ = ip(&["-n", &self.a, "link", "set", &self.dev_a, "up"]);
    }

    /// Shapes both directions to `mbit` Mbit/s with a token bucket (car Wi-Fi), plus `delay_ms`
    /// of netem delay where the kernel has netem; returns whether the delay was applied.
    pub fn shape(&self, mbit: u32, delay_ms: u32) -> Result<bool, String> {
        let mut delayed = delay_ms > 0;
        for (ns, dev) in [(&self.a, &self.dev_a), (&self.b, &self.dev_b)] {
            let tc = |args: &[&str]| -> Result<(), String> {
                let out = Command::new("ip")
                    .args(["netns", "exec", ns, "tc"])
                    .args(args)
                    .output()
                    .map_err(|e| e.to_string())?;
                if out.status.success() {
                    Ok(())
                } else {
                    Err(String::from_utf8_lossy(&out.stderr).trim().to_string())
                }
            };
            let rate = format!("{mbit}mbit");
            let netem = delayed
                && tc(&[
                    "qdisc",
                    "replace",
                    "dev",
                    dev,
                    "root",
                    "handle",
                    "1:",
                    "netem",
                    "delay",
                    &format!("{delay_ms}ms"),
                ])
                .is_ok();
            if netem {
                tc(&[
                    "qdisc", "add", "dev", dev, "parent", "1:1", "handle", "10:", "tbf", "rate",
                    &rate, "burst", "256kb", "latency", "100ms",
                ])?;
            } else {
                delayed = false;
                tc(&[
                    "qdisc", "replace", "dev", dev, "root", "tbf", "rate", &rate, "burst", "256kb",
                    "latency", "100ms",
                ])?;
            }
        }
        Ok(delayed)
    }

    /// `ip netns exec NS` in front of a program.
    pub fn exec(ns: &str, program: &std::path::Path) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", ns]).arg(program);
        c
    }
}

impl Drop for NetPair {
    fn drop(&mut self) {
        let _ = ip(&["netns", "del", &self.a]);
        let _ = ip(&["netns", "del", &self.b]);
    }
}
