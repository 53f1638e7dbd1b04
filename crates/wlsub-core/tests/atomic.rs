//! `write_atomic`: the file appears complete or not at all, planted links are never followed,
//! permissions are kept, long names work and leftovers of killed runs are cleaned up.

use std::fs;
use std::io;
use std::path::Path;
use std::time::{Duration, SystemTime};

use wlsub_core::output::{STALE_AFTER, TEMP_PREFIX, TEMP_SUFFIX, is_temp_name, write_atomic};

fn temps(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .expect("dir")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| is_temp_name(n))
        .collect();
    v.sort();
    v
}

#[test]
fn a_failed_write_leaves_the_old_file_and_no_temporary() {
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("keep.txt");
    fs::write(&path, "old").expect("seed");
    let r = write_atomic(&path, |w| {
        w.write_all(&vec![b'x'; 200_000])?;
        Err(io::Error::other("disk full"))
    });
    assert_eq!(r.err().map(|e| e.to_string()).as_deref(), Some("disk full"));
    assert_eq!(fs::read_to_string(&path).expect("read"), "old");
    assert!(temps(dir.path()).is_empty());
    write_atomic(&path, |w| w.write_all(b"new")).expect("write");
    assert_eq!(fs::read_to_string(&path).expect("read"), "new");
    assert!(temps(dir.path()).is_empty());
}

/// As the shell's `>`: a link stays a link and the file it leads to gets the content (a
/// relative link, a chain of two, and a link to a file not there yet).
#[cfg(unix)]
#[test]
fn a_symlink_at_the_destination_stays_and_its_target_is_written() {
    let dir = tempfile::tempdir().expect("dir");
    let sub = dir.path().join("data");
    fs::create_dir(&sub).expect("sub");
    let target = sub.join("curve.csv");
    fs::write(&target, "old").expect("target");
    let link = dir.path().join("out.csv");
    std::os::unix::fs::symlink("data/curve.csv", &link).expect("link");
    let chain = dir.path().join("again.csv");
    std::os::unix::fs::symlink("out.csv", &chain).expect("chain");
    for (via, text) in [(&link, "1,2\n"), (&chain, "3,4\n")] {
        write_atomic(via, |w| w.write_all(text.as_bytes())).expect("write");
        assert!(
            fs::symlink_metadata(&link)
                .expect("meta")
                .file_type()
                .is_symlink()
        );
        assert!(
            fs::symlink_metadata(&chain)
                .expect("meta")
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read_to_string(&target).expect("target"), text);
        assert!(temps(dir.path()).is_empty() && temps(&sub).is_empty());
    }
    let dangling = dir.path().join("new.csv");
    std::os::unix::fs::symlink("data/later.csv", &dangling).expect("dangling");
    write_atomic(&dangling, |w| w.write_all(b"5,6\n")).expect("write");
    assert_eq!(
        fs::read_to_string(sub.join("later.csv")).expect("made"),
        "5,6\n"
    );
    // A loop of links is an error, not a hang.
    std::os::unix::fs::symlink("loop-b", dir.path().join("loop-a")).expect("a");
    std::os::unix::fs::symlink("loop-a", dir.path().join("loop-b")).expect("b");
    let e = write_atomic(&dir.path().join("loop-a"), |w| w.write_all(b"x")).expect_err("loop");
    assert!(e.to_string().contains("symbolic links"), "{e}");
}

/// A read-only file is refused and kept, as the shell's `>` refuses it; a named pipe is
/// written to in place (it stays a pipe, and its reader gets the content).
#[cfg(unix)]
#[test]
fn read_only_files_are_kept_and_pipes_written_in_place() {
    use std::os::unix::fs::{FileTypeExt, PermissionsExt};
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("precious.csv");
    fs::write(&path, "precious").expect("seed");
    fs::set_permissions(&path, fs::Permissions::from_mode(0o444)).expect("chmod");
    let e = write_atomic(&path, |w| w.write_all(b"1,2\n")).expect_err("read-only");
    assert_eq!(e.kind(), io::ErrorKind::PermissionDenied);
    assert!(e.to_string().contains("read-only"), "{e}");
    assert_eq!(fs::read_to_string(&path).expect("read"), "precious");
    assert!(temps(dir.path()).is_empty());

    let fifo = dir.path().join("pipe.csv");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("no mkfifo: the pipe case is not tested");
        return;
    }
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || fs::read_to_string(fifo))
    };
    write_atomic(&fifo, |w| w.write_all(b"7,8\n")).expect("write");
    assert_eq!(reader.join().expect("reader").expect("read"), "7,8\n");
    let meta = fs::symlink_metadata(&fifo).expect("meta");
    assert!(meta.file_type().is_fifo(), "still a pipe");
    assert!(temps(dir.path()).is_empty());
}

#[cfg(unix)]
#[test]
fn links_planted_at_the_old_guessable_names_are_not_followed() {
    let dir = tempfile::tempdir().expect("dir");
    let victim = dir.path().join("victim.txt");
    fs::write(&victim, "precious").expect("victim");
    let path = dir.path().join("out.obj");
    // The names the temporary file used to have, and a few of the new pattern.
    let planted = [
        format!(".out.obj.{}.tmp", std::process::id()),
        format!("{TEMP_PREFIX}out.obj.{TEMP_SUFFIX}"),
        format!("{TEMP_PREFIX}out.obj.aaaaaaaaaaaa{TEMP_SUFFIX}"),
    ];
    for name in &planted {
        std::os::unix::fs::symlink(&victim, dir.path().join(name)).expect("plant");
    }
    write_atomic(&path, |w| w.write_all(b"v 0 0 0\n")).expect("write");
    assert_eq!(fs::read_to_string(&victim).expect("victim"), "precious");
    assert_eq!(fs::read_to_string(&path).expect("out"), "v 0 0 0\n");
    for name in &planted {
        let m = fs::symlink_metadata(dir.path().join(name)).expect("still there");
        assert!(m.file_type().is_symlink());
    }
}

#[cfg(unix)]
#[test]
fn permissions_are_kept_and_new_files_get_the_usual_ones() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("shared.csv");
    fs::write(&path, "old").expect("seed");
    fs::set_permissions(&path, fs::Permissions::from_mode(0o640)).expect("chmod");
    write_atomic(&path, |w| w.write_all(b"new")).expect("write");
    let mode = fs::metadata(&path).expect("meta").permissions().mode() & 0o7777;
    assert_eq!(mode, 0o640);
    fs::set_permissions(&path, fs::Permissions::from_mode(0o604)).expect("chmod");
    write_atomic(&path, |w| w.write_all(b"newer")).expect("write");
    let mode = fs::metadata(&path).expect("meta").permissions().mode() & 0o7777;
    assert_eq!(mode, 0o604);
    // A new file gets what `File::create` gives (0666 less the umask), not 0600.
    let plain = dir.path().join("plain.csv");
    fs::File::create(&plain).expect("create");
    let fresh = dir.path().join("fresh.csv");
    write_atomic(&fresh, |w| w.write_all(b"x")).expect("write");
    let mode_of = |p: &Path| fs::metadata(p).expect("meta").permissions().mode() & 0o7777;
    assert_eq!(mode_of(&fresh), mode_of(&plain));
}

/// A file shared with a group (or, saved by the superuser, owned by another user) keeps its
/// owner and group when it is replaced. Other users may only give their files to groups they
/// are in, so without the rights to set up another owner the test has nothing to check.
#[cfg(unix)]
#[test]
fn owner_and_group_are_kept() {
    use std::os::unix::fs::MetadataExt;
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("team.json");
    fs::write(&path, "old").expect("seed");
    let (uid, gid) = (65534, 65534);
    if std::os::unix::fs::chown(&path, Some(uid), Some(gid)).is_err() {
        eprintln!("not allowed to give a file to another owner here; nothing to check");
        return;
    }
    write_atomic(&path, |w| w.write_all(b"new")).expect("write");
    let meta = fs::metadata(&path).expect("meta");
    assert_eq!(fs::read_to_string(&path).expect("read"), "new");
    assert_eq!((meta.uid(), meta.gid()), (uid, gid));
    // A new file is this process's.
    let fresh = dir.path().join("fresh.json");
    write_atomic(&fresh, |w| w.write_all(b"x")).expect("write");
    let mine = fs::metadata(dir.path()).expect("dir meta");
    assert_eq!(fs::metadata(&fresh).expect("meta").uid(), mine.uid());
}

#[test]
fn a_250_character_name_works() {
    let dir = tempfile::tempdir().expect("dir");
    let name = format!("{}.csv", "n".repeat(246));
    assert_eq!(name.len(), 250);
    let path = dir.path().join(&name);
    write_atomic(&path, |w| w.write_all(b"1,2\n")).expect("write");
    assert_eq!(fs::read_to_string(&path).expect("read"), "1,2\n");
    write_atomic(&path, |w| w.write_all(b"3,4\n")).expect("rewrite");
    assert_eq!(fs::read_to_string(&path).expect("read"), "3,4\n");
    assert!(temps(dir.path()).is_empty());
}

#[test]
fn stale_temporaries_of_ours_are_removed_and_nothing_else() {
    let dir = tempfile::tempdir().expect("dir");
    let old = SystemTime::now() - STALE_AFTER - Duration::from_secs(60);
    let plant = |name: &str, age: SystemTime| {
        let p = dir.path().join(name);
        fs::write(&p, vec![0u8; 4096]).expect("plant");
        fs::File::options()
            .write(true)
            .open(&p)
            .and_then(|f| f.set_modified(age))
            .expect("age");
        p
    };
    let stale = plant(
        &format!("{TEMP_PREFIX}big.csv.0123456789ab{TEMP_SUFFIX}"),
        old,
    );
    let fresh = plant(
        &format!("{TEMP_PREFIX}big.csv.ba9876543210{TEMP_SUFFIX}"),
        SystemTime::now(),
    );
    let foreign = plant("notes.tmp", old);
    let similar = plant(".wlsub-tmp.tmp", old);
    write_atomic(&dir.path().join("out.csv"), |w| w.write_all(b"1,2\n")).expect("write");
    assert!(!stale.exists(), "the stale temporary is removed");
    assert!(fresh.exists(), "a temporary being written is kept");
    assert!(foreign.exists() && similar.exists(), "other files are kept");
}
