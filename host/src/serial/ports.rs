//! The serial ports of this machine and what is known about each (`vestib ports`).
//!
//! `serialport` is built without libudev, so on Linux the ports are found by reading
//! sysfs directly, as udev-less tools do: every `/sys/class/tty/NAME` with a `device`
//! link is a port (virtual consoles, `ptmx` and `console` have none; Bluetooth
//! `rfcomm*` may have none and are kept). The device directory is followed up the
//! device tree: a directory holding `idVendor` and `idProduct` is the USB device (its
//! `manufacturer`, `product` and `serial` name it), a `pci` subsystem makes a PCI port,
//! `bluetooth` a Bluetooth one, and anything else (`pnp`, `platform`, `amba`) an
//! on-board UART of unknown kind. Legacy `ttyS*` entries that the 8250 driver creates
//! for every possible port, present or not, are skipped when the UART type is 0
//! (`PORT_UNKNOWN`: nothing answered) or they have neither port I/O nor memory-mapped
//! I/O. Elsewhere, and to complete what sysfs does not say, `serialport`'s own list is
//! merged in. Pseudo-terminals (`vestib emulate --pty`) are not devices and are never
//! listed.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

/// What kind of port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PortKind {
    Usb,
    Pci,
    Bluetooth,
    Unknown,
}

impl PortKind {
    pub fn label(self) -> &'static str {
        match self {
            PortKind::Usb => "USB",
            PortKind::Pci => "PCI",
            PortKind::Bluetooth => "Bluetooth",
            PortKind::Unknown => "unknown",
        }
    }
}

/// One serial port and what is known about it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct PortInfo {
    /// Device file to open, e.g. `/dev/ttyUSB0`.
    pub path: String,
    pub kind: PortKind,
    /// USB vendor id, 4 hex digits.
    pub vid: Option<String>,
    /// USB product id, 4 hex digits.
    pub pid: Option<String>,
    pub manufacturer: Option<String>,
    pub product: Option<String>,
    pub serial_number: Option<String>,
    /// Kernel driver (`ftdi_sio`, `cdc_acm`, `cp210x`, `serial`, ...), when sysfs names it.
    pub driver: Option<String>,
    /// Bus of a port of unknown kind (`pnp`, `platform`, `amba`), when sysfs names it.
    pub bus: Option<String>,
}

impl PortInfo {
    fn new(path: String, kind: PortKind) -> Self {
        Self {
            path,
            kind,
            vid: None,
            pid: None,
            manufacturer: None,
            product: None,
            serial_number: None,
            driver: None,
            bus: None,
        }
    }

    /// Fills the fields this one lacks from `other` (the same port seen another way).
    fn complete_from(&mut self, other: &PortInfo) {
        if self.kind == PortKind::Unknown {
            self.kind = other.kind;
        }
        let fill = |a: &mut Option<String>, b: &Option<String>| {
            if a.is_none() {
                a.clone_from(b);
            }
        };
        fill(&mut self.vid, &other.vid);
        fill(&mut self.pid, &other.pid);
        fill(&mut self.manufacturer, &other.manufacturer);
        fill(&mut self.product, &other.product);
        fill(&mut self.serial_number, &other.serial_number);
        fill(&mut self.driver, &other.driver);
        fill(&mut self.bus, &other.bus);
    }
}

/// The result of reading sysfs: the ports, and the `/dev` paths of entries that were
/// deliberately left out (legacy 8250 placeholders), so that another source does not
/// bring them back.
#[derive(Debug, Default)]
pub struct SysfsScan {
    pub ports: Vec<PortInfo>,
    pub skipped: Vec<String>,
}

/// How far up the device tree to look for the USB device or the bus.
const MAX_DEPTH: usize = 8;

/// Reads `tty_class` (normally `/sys/class/tty`); device files are looked for in
/// `dev_dir` (normally `/dev`), and entries without one are left out.
pub fn scan_sysfs(tty_class: &Path, dev_dir: &Path) -> SysfsScan {
    let mut scan = SysfsScan::default();
    let Ok(entries) = fs::read_dir(tty_class) else {
        return scan;
    };
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .collect();
    names.sort();
    for name in names {
        let entry = tty_class.join(&name);
        let dev = dev_dir.join(&name);
        let dev_path = dev.to_string_lossy().into_owned();
        let device = entry.join("device");
        let info = if name.starts_with("rfcomm") && !device.exists() {
            Some(PortInfo::new(dev_path.clone(), PortKind::Bluetooth))
        } else if let Ok(dir) = device.canonicalize() {
            if name.starts_with("ttyS") && is_legacy_placeholder(&entry, &dir) {
                scan.skipped.push(dev_path.clone());
                None
            } else {
                Some(describe_device(
                    dev_path.clone(),
                    &dir,
                    name.starts_with("rfcomm"),
                ))
            }
        } else {
            None
        };
        if let Some(info) = info {
            if dev.exists() {
                scan.ports.push(info);
            }
        }
    }
    scan
}

/// A `ttyS*` that the 8250 driver made for a port that is not there: driven by
/// `serial8250` (anywhere up the device tree) and with UART type 0, or with neither
/// port I/O nor memory-mapped I/O.
fn is_legacy_placeholder(entry: &Path, device_dir: &Path) -> bool {
    let by_8250 = ancestors(device_dir).any(|d| driver_name(d).is_some_and(|n| n == "serial8250"));
    if !by_8250 {
        return false;
    }
    let number = |file: &str| read_trimmed(&entry.join(file)).and_then(|s| parse_int(&s));
    let unknown_type = number("type") == Some(0);
    let no_io = number("port").unwrap_or(0) == 0 && number("iomem_base").unwrap_or(0) == 0;
    unknown_type || no_io
}

/// What the device tree says about the port whose `device` link resolves to `dir`.
fn describe_device(path: String, dir: &Path, rfcomm: bool) -> PortInfo {
    let mut info = PortInfo::new(path, PortKind::Unknown);
    if rfcomm {
        info.kind = PortKind::Bluetooth;
    }
    for d in ancestors(dir) {
        if info.driver.is_none() {
            // serial-base's own `port`/`ctrl` drivers say nothing about the hardware.
            info.driver = driver_name(d).filter(|n| {
                subsystem(d).as_deref() != Some("serial-base") || (n != "port" && n != "ctrl")
            });
        }
        if d.join("idVendor").is_file() && d.join("idProduct").is_file() {
            info.kind = PortKind::Usb;
            info.vid = read_hex_id(&d.join("idVendor"));
            info.pid = read_hex_id(&d.join("idProduct"));
            info.manufacturer = read_trimmed(&d.join("manufacturer"));
            info.product = read_trimmed(&d.join("product"));
            info.serial_number = read_trimmed(&d.join("serial"));
            return info;
        }
        match subsystem(d).as_deref() {
            // A USB interface or usb-serial port: the device is further up.
            Some("usb") | Some("usb-serial") | Some("serial-base") | Some("tty") | None => {}
            Some("pci") => {
                info.kind = PortKind::Pci;
                return info;
            }
            Some("bluetooth") => {
                info.kind = PortKind::Bluetooth;
                return info;
            }
            Some(bus) => {
                info.bus = Some(bus.to_string());
                return info;
            }
        }
    }
    info
}

/// `dir` and its parents, up to [`MAX_DEPTH`] levels, stopping at the `devices` root.
fn ancestors(dir: &Path) -> impl Iterator<Item = &Path> {
    dir.ancestors()
        .take(MAX_DEPTH)
        .take_while(|d| d.file_name().is_some_and(|n| n != "devices"))
}

fn link_name(link: &Path) -> Option<String> {
    let target = fs::read_link(link).ok()?;
    target.file_name()?.to_str().map(str::to_string)
}

fn driver_name(dir: &Path) -> Option<String> {
    link_name(&dir.join("driver"))
}

fn subsystem(dir: &Path) -> Option<String> {
    link_name(&dir.join("subsystem"))
}

fn read_trimmed(path: &Path) -> Option<String> {
    let s = fs::read_to_string(path).ok()?;
    let s = s.trim();
    (!s.is_empty()).then(|| s.to_string())
}

fn read_hex_id(path: &Path) -> Option<String> {
    let s = read_trimmed(path)?;
    let v = u16::from_str_radix(s.trim_start_matches("0x"), 16).ok()?;
    Some(format!("{v:04x}"))
}

/// A decimal or `0x` hexadecimal integer, as sysfs writes them.
fn parse_int(s: &str) -> Option<u64> {
    match s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")) {
        Some(hex) => u64::from_str_radix(hex, 16).ok(),
        None => s.parse().ok(),
    }
}

/// `serialport`'s own list, in our terms.
fn from_serialport() -> Vec<PortInfo> {
    let Ok(list) = serialport::available_ports() else {
        return Vec::new();
    };
    list.into_iter()
        .map(|p| {
            let mut info = PortInfo::new(p.port_name, PortKind::Unknown);
            match p.port_type {
                serialport::SerialPortType::UsbPort(u) => {
                    info.kind = PortKind::Usb;
                    info.vid = Some(format!("{:04x}", u.vid));
                    info.pid = Some(format!("{:04x}", u.pid));
                    info.manufacturer = u.manufacturer;
                    info.product = u.product;
                    info.serial_number = u.serial_number;
                }
                serialport::SerialPortType::PciPort => info.kind = PortKind::Pci,
                serialport::SerialPortType::BluetoothPort => info.kind = PortKind::Bluetooth,
                serialport::SerialPortType::Unknown => {}
            }
            info
        })
        .collect()
}

/// The ports of this machine, sorted by path.
pub fn list_ports() -> Vec<PortInfo> {
    let tty_class = Path::new("/sys/class/tty");
    let mut by_path: BTreeMap<String, PortInfo> = BTreeMap::new();
    let mut skipped = Vec::new();
    if cfg!(target_os = "linux") {
        let scan = scan_sysfs(tty_class, Path::new("/dev"));
        skipped = scan.skipped;
        for p in scan.ports {
            by_path.insert(p.path.clone(), p);
        }
    }
    // serialport's Linux scan panics without /sys/class/tty; elsewhere it is the source.
    if !cfg!(target_os = "linux") || tty_class.is_dir() {
        for p in from_serialport() {
            if skipped.contains(&p.path) {
                continue;
            }
            match by_path.get_mut(&p.path) {
                Some(known) => known.complete_from(&p),
                None => {
                    by_path.insert(p.path.clone(), p);
                }
            }
        }
    }
    by_path.into_values().collect()
}

/// One line per port: path, kind, then what is known.
pub fn describe(p: &PortInfo) -> String {
    let mut parts = vec![p.kind.label().to_string()];
    if let (Some(v), Some(d)) = (&p.vid, &p.pid) {
        parts.push(format!("{v}:{d}"));
    }
    for s in [&p.manufacturer, &p.product].into_iter().flatten() {
        parts.push(s.clone());
    }
    if let Some(s) = &p.serial_number {
        parts.push(format!("serial {s}"));
    }
    let mut via = Vec::new();
    if let Some(b) = &p.bus {
        via.push(format!("bus {b}"));
    }
    if let Some(d) = &p.driver {
        via.push(format!("driver {d}"));
    }
    if !via.is_empty() {
        parts.push(format!("({})", via.join(", ")));
    }
    format!("{}  {}", p.path, parts.join("  "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::symlink;
    use std::path::PathBuf;

    /// A fake `/sys` and `/dev` under one temporary folder.
    struct FakeSys {
        root: tempfile::TempDir,
    }

    impl FakeSys {
        fn new() -> Self {
            let root = tempfile::tempdir().expect("tempdir");
            for d in [
                "sys/class/tty",
                "sys/bus/usb",
                "sys/bus/usb-serial",
                "sys/bus/pci",
                "sys/bus/pnp",
                "sys/bus/platform",
                "sys/bus/serial-base",
                "sys/bus/usb/drivers/cdc_acm",
                "sys/bus/usb-serial/drivers/ftdi_sio",
                "sys/bus/platform/drivers/serial8250",
                "sys/bus/pnp/drivers/serial",
                "sys/bus/serial-base/drivers/port",
                "sys/bus/pci/drivers/serial",
                "dev",
            ] {
                fs::create_dir_all(root.path().join(d)).expect("mkdir");
            }
            Self { root }
        }
        fn p(&self, rel: &str) -> PathBuf {
            self.root.path().join(rel)
        }
        fn dir(&self, rel: &str) -> PathBuf {
            let p = self.p(rel);
            fs::create_dir_all(&p).expect("mkdir");
            p
        }
        fn file(&self, rel: &str, text: &str) {
            let p = self.p(rel);
            fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
            fs::write(p, text).expect("write");
        }
        fn link(&self, rel: &str, target_rel: &str) {
            symlink(self.p(target_rel), self.p(rel)).expect("symlink");
        }
        /// A tty class entry NAME whose device is `device_rel`, with a /dev node.
        fn tty(&self, name: &str, device_rel: Option<&str>) {
            self.dir(&format!("sys/class/tty/{name}"));
            if let Some(d) = device_rel {
                self.link(&format!("sys/class/tty/{name}/device"), d);
            }
            self.file(&format!("dev/{name}"), "");
        }
        fn scan(&self) -> SysfsScan {
            scan_sysfs(&self.p("sys/class/tty"), &self.p("dev"))
        }
    }

    fn usb_device(s: &FakeSys, dev: &str) {
        s.file(&format!("{dev}/idVendor"), "0403\n");
        s.file(&format!("{dev}/idProduct"), "6001\n");
        s.file(&format!("{dev}/manufacturer"), "FTDI\n");
        s.file(&format!("{dev}/product"), "FT232R USB UART\n");
        s.file(&format!("{dev}/serial"), "A50285BI\n");
        s.link(&format!("{dev}/subsystem"), "sys/bus/usb");
    }

    #[test]
    fn usb_serial_acm_pci_and_legacy_ports() {
        let s = FakeSys::new();
        // ttyUSB0: usb-serial port under a USB interface under the USB device.
        let dev = "sys/devices/pci0000:00/0000:00:14.0/usb1/1-2";
        usb_device(&s, dev);
        let intf = format!("{dev}/1-2:1.0");
        s.dir(&intf);
        s.link(&format!("{intf}/subsystem"), "sys/bus/usb");
        let port = format!("{intf}/ttyUSB0");
        s.dir(&port);
        s.link(&format!("{port}/subsystem"), "sys/bus/usb-serial");
        s.link(
            &format!("{port}/driver"),
            "sys/bus/usb-serial/drivers/ftdi_sio",
        );
        s.tty("ttyUSB0", Some(&port));
        // ttyACM0: the device link is the interface itself; no serial number.
        let dev2 = "sys/devices/pci0000:00/0000:00:14.0/usb1/1-3";
        s.file(&format!("{dev2}/idVendor"), "2341\n");
        s.file(&format!("{dev2}/idProduct"), "0043\n");
        s.file(&format!("{dev2}/product"), "Arduino Uno\n");
        let intf2 = format!("{dev2}/1-3:1.0");
        s.dir(&intf2);
        s.link(&format!("{intf2}/subsystem"), "sys/bus/usb");
        s.link(&format!("{intf2}/driver"), "sys/bus/usb/drivers/cdc_acm");
        s.tty("ttyACM0", Some(&intf2));
        // ttyS4: a PCI UART behind serial-base (kernel 6.x layout).
        let pci = "sys/devices/pci0000:00/0000:00:16.3";
        s.dir(pci);
        s.link(&format!("{pci}/subsystem"), "sys/bus/pci");
        s.link(&format!("{pci}/driver"), "sys/bus/pci/drivers/serial");
        let base = format!("{pci}/0000:00:16.3:0/0000:00:16.3:0.0");
        s.dir(&base);
        s.link(&format!("{base}/subsystem"), "sys/bus/serial-base");
        s.link(
            &format!("{base}/driver"),
            "sys/bus/serial-base/drivers/port",
        );
        s.tty("ttyS4", Some(&base));
        s.file("sys/class/tty/ttyS4/type", "4\n");
        s.file("sys/class/tty/ttyS4/port", "0x0\n");
        s.file("sys/class/tty/ttyS4/iomem_base", "0xFE03A000\n");
        // ttyS0: a real on-board UART on pnp; ttyS1: an 8250 placeholder (type 0).
        let pnp = "sys/devices/pnp0/00:04";
        s.dir(pnp);
        s.link(&format!("{pnp}/subsystem"), "sys/bus/pnp");
        s.link(&format!("{pnp}/driver"), "sys/bus/pnp/drivers/serial");
        s.tty("ttyS0", Some(pnp));
        s.file("sys/class/tty/ttyS0/type", "4\n");
        s.file("sys/class/tty/ttyS0/port", "0x3F8\n");
        let plat = "sys/devices/platform/serial8250";
        s.dir(plat);
        s.link(&format!("{plat}/subsystem"), "sys/bus/platform");
        s.link(
            &format!("{plat}/driver"),
            "sys/bus/platform/drivers/serial8250",
        );
        s.tty("ttyS1", Some(plat));
        s.file("sys/class/tty/ttyS1/type", "0\n");
        s.file("sys/class/tty/ttyS1/port", "0x2F8\n");
        // ttyS2: an 8250 placeholder on a 6.x kernel (serial-base under the platform).
        let base2 = format!("{plat}/serial8250:0/serial8250:0.2");
        s.dir(&base2);
        s.link(&format!("{base2}/subsystem"), "sys/bus/serial-base");
        s.link(
            &format!("{base2}/driver"),
            "sys/bus/serial-base/drivers/port",
        );
        s.tty("ttyS2", Some(&base2));
        s.file("sys/class/tty/ttyS2/type", "0\n");
        s.file("sys/class/tty/ttyS2/port", "0x0\n");
        // Virtual consoles and ptmx have no device; ttyUSB9 has no /dev node.
        s.tty("tty1", None);
        s.tty("ptmx", None);
        s.dir("sys/class/tty/ttyUSB9");
        s.link("sys/class/tty/ttyUSB9/device", &port);

        let scan = s.scan();
        let dev = |n: &str| s.p(&format!("dev/{n}")).to_string_lossy().into_owned();
        let paths: Vec<&str> = scan.ports.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(
            paths,
            [dev("ttyACM0"), dev("ttyS0"), dev("ttyS4"), dev("ttyUSB0")]
        );
        assert_eq!(scan.skipped, [dev("ttyS1"), dev("ttyS2")]);

        let acm = &scan.ports[0];
        assert_eq!(acm.kind, PortKind::Usb);
        assert_eq!(
            (acm.vid.as_deref(), acm.pid.as_deref()),
            (Some("2341"), Some("0043"))
        );
        assert_eq!(acm.product.as_deref(), Some("Arduino Uno"));
        assert_eq!(
            (acm.manufacturer.as_deref(), acm.serial_number.as_deref()),
            (None, None)
        );
        assert_eq!(acm.driver.as_deref(), Some("cdc_acm"));

        let s0 = &scan.ports[1];
        assert_eq!(
            (s0.kind, s0.bus.as_deref()),
            (PortKind::Unknown, Some("pnp"))
        );
        assert_eq!(s0.driver.as_deref(), Some("serial"));
        let s4 = &scan.ports[2];
        assert_eq!(
            (s4.kind, s4.driver.as_deref()),
            (PortKind::Pci, Some("serial"))
        );

        let usb = &scan.ports[3];
        assert_eq!(usb.kind, PortKind::Usb);
        assert_eq!(
            (usb.vid.as_deref(), usb.pid.as_deref()),
            (Some("0403"), Some("6001"))
        );
        assert_eq!(usb.manufacturer.as_deref(), Some("FTDI"));
        assert_eq!(usb.product.as_deref(), Some("FT232R USB UART"));
        assert_eq!(usb.serial_number.as_deref(), Some("A50285BI"));
        assert_eq!(usb.driver.as_deref(), Some("ftdi_sio"));
        let line = describe(usb);
        assert!(
            line.ends_with(
                "USB  0403:6001  FTDI  FT232R USB UART  serial A50285BI  (driver ftdi_sio)"
            ),
            "{line}"
        );
    }

    #[test]
    fn bluetooth_and_missing_tree() {
        let s = FakeSys::new();
        s.tty("rfcomm0", None);
        let scan = s.scan();
        assert_eq!(scan.ports.len(), 1);
        assert_eq!(scan.ports[0].kind, PortKind::Bluetooth);
        let none = scan_sysfs(&s.p("no/such/dir"), &s.p("dev"));
        assert!(none.ports.is_empty() && none.skipped.is_empty());
    }

    #[test]
    fn sysfs_numbers() {
        assert_eq!(parse_int("0x3F8"), Some(0x3f8));
        assert_eq!(parse_int("0"), Some(0));
        assert_eq!(parse_int("4"), Some(4));
        assert_eq!(parse_int("x"), None);
    }
}
