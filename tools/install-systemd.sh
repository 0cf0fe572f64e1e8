#!/bin/sh
# install-systemd.sh DESTDIR PREFIX - install mocapd's systemd units (mocapd,
# mocap-web; with
# PREFIX substituted), udev rules, sysusers.d and tmpfiles.d entries.
# Called by `make install`; DESTDIR may be empty. Paths follow Debian:
# units and rules under /lib (merged /usr: the same as /usr/lib), which
# systemd and udev read whatever PREFIX the binaries went to.
set -eu
if [ $# -ne 2 ]; then
	echo "usage: $0 DESTDIR PREFIX" >&2
	exit 2
fi
DESTDIR=$1
PREFIX=$2
case "$PREFIX" in
/*) ;;
*) echo "install-systemd: PREFIX '$PREFIX' must be an absolute path" >&2; exit 2 ;;
esac
case "$PREFIX" in
*[!A-Za-z0-9/._+-]*)
	echo "install-systemd: PREFIX '$PREFIX' has characters a unit file path cannot take" >&2
	exit 2 ;;
esac
here=$(cd "$(dirname "$0")/.." && pwd)
src=$here/systemd
unitdir=$DESTDIR/lib/systemd/system
rulesdir=$DESTDIR/lib/udev/rules.d
sysusersdir=$DESTDIR/usr/lib/sysusers.d
tmpfilesdir=$DESTDIR/usr/lib/tmpfiles.d

install -d "$unitdir" "$rulesdir" "$sysusersdir" "$tmpfilesdir"
for u in mocapd.service mocap-web.service; do
	sed "s|@PREFIX@|$PREFIX|g" "$src/$u" >"$unitdir/$u.tmp"
	chmod 0644 "$unitdir/$u.tmp"
	mv "$unitdir/$u.tmp" "$unitdir/$u"
done
install -m 0644 "$src/60-mocapd.rules" "$rulesdir/60-mocapd.rules"
install -m 0644 "$src/mocapd.sysusers" "$sysusersdir/mocapd.conf"
install -m 0644 "$src/mocapd.tmpfiles" "$tmpfilesdir/mocapd.conf"

# On the live system (no DESTDIR), make it take effect now.
if [ -z "$DESTDIR" ]; then
	command -v systemd-sysusers >/dev/null && systemd-sysusers mocapd.conf || true
	command -v systemd-tmpfiles >/dev/null && systemd-tmpfiles --create mocapd.conf || true
	command -v udevadm >/dev/null && udevadm control --reload 2>/dev/null &&
		udevadm trigger --subsystem-match=usb --subsystem-match=gpio 2>/dev/null || true
	[ -d /run/systemd/system ] && systemctl daemon-reload || true
fi
echo "install-systemd: unit, udev rules, sysusers and tmpfiles installed under '${DESTDIR:-/}'"
