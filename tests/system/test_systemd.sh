#!/bin/bash
# test_systemd.sh - the systemd files hold up: every unit passes
# `systemd-analyze verify` with nothing at all on stderr (it only warns on
# unknown keys, exit 0: docs/facts.md), the service's offline security exposure
# is printed and must be <= 2.0, tools/install-systemd.sh stages every
# file with PREFIX substituted, and the sysusers/tmpfiles entries apply
# cleanly to an empty root.
cd "$(dirname "$0")/../.." || exit 1
. tests/lib.sh
command -v systemd-analyze >/dev/null || skip "systemd-analyze is not installed"
tmp=$(mktemp -d /tmp/mocap-systemd-XXXXXX)
trap 'rm -rf "$tmp"' EXIT

# verify needs ExecStart= to name an executable: a prefix whose bin/mocapd
# is the binary just built.
mocapd=$(realpath "$BIN/mocapd" 2>/dev/null)
check "$BIN/mocapd is built" [ -x "$mocapd" ]
mkdir -p "$tmp/prefix/bin" "$tmp/units"
ln -sf "$mocapd" "$tmp/prefix/bin/mocapd"
ln -sf "$(realpath "$BIN/mocap-web")" "$tmp/prefix/bin/mocap-web"

units=$(ls systemd/*.service systemd/*.socket systemd/*.timer systemd/*.path 2>/dev/null)
check "there is a unit to verify ($(echo $units))" [ -n "$units" ]
for u in $units; do
	out=$tmp/units/$(basename "$u")
	sed "s|@PREFIX@|$tmp/prefix|g" "$u" >"$out"
	(cd "$tmp/units" && systemd-analyze verify --man=no "$out") \
		>"$tmp/verify.out" 2>"$tmp/verify.err"
	rc=$?
	sed 's/^/# verify: /' "$tmp/verify.err"
	check "systemd-analyze verify $(basename "$u"): exit $rc, $(wc -l <"$tmp/verify.err") stderr lines" \
		[ "$rc" -eq 0 -a ! -s "$tmp/verify.err" ]
	check "$(basename "$u"): no @PREFIX@ left after substitution" \
		sh -c "! grep -q @PREFIX@ '$out'"
done

svc=$tmp/units/mocapd.service
systemd-analyze security --offline=yes "$svc" >"$tmp/sec.out" 2>&1
grep '✗' "$tmp/sec.out" | sed 's/  */ /g; s/^/# /'
score=$(sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\).*/\1/p' "$tmp/sec.out")
echo "# systemd-analyze security --offline=yes mocapd.service: exposure ${score:-?}"
check "mocapd.service exposure score ${score:-?} <= 2.0" \
	awk -v s="${score:-99}" 'BEGIN { exit !(s <= 2.0) }'
for key in Type=notify WatchdogSec= Restart=on-failure StartLimitIntervalSec= \
	StartLimitBurst= User=mocapd StateDirectory=mocapd ProtectSystem=strict \
	ProtectHome=yes PrivateTmp=yes NoNewPrivileges=yes DevicePolicy=closed \
	"DeviceAllow=char-usb_device" "DeviceAllow=char-gpiochip" \
	"RestrictAddressFamilies=AF_UNIX AF_INET AF_INET6 AF_NETLINK" \
	SystemCallFilter=@system-service MemoryDenyWriteExecute=yes \
	"ExecStartPre=$tmp/prefix/bin/mocapd --check-config" "ExecReload=/bin/kill -HUP"; do
	check "mocapd.service sets $key" grep -q "^$key" "$svc"
done

# make install's helper, into a staging DESTDIR.
sh tools/install-systemd.sh "$tmp/stage" /opt/mocap >"$tmp/inst.out" 2>&1
check "install-systemd.sh DESTDIR PREFIX exits 0" [ $? -eq 0 ]
for f in lib/systemd/system/mocapd.service lib/udev/rules.d/60-mocapd.rules \
	usr/lib/sysusers.d/mocapd.conf usr/lib/tmpfiles.d/mocapd.conf; do
	check "staged $f (mode $(stat -c %a "$tmp/stage/$f" 2>/dev/null))" \
		[ "$(stat -c %a "$tmp/stage/$f" 2>/dev/null)" = 644 ]
done
check "the staged unit runs /opt/mocap/bin/mocapd" \
	grep -q '^ExecStart=/opt/mocap/bin/mocapd ' "$tmp/stage/lib/systemd/system/mocapd.service"
check "install-systemd.sh refuses a relative PREFIX" \
	sh -c "! sh tools/install-systemd.sh '$tmp/stage2' opt/mocap 2>/dev/null"

# sysusers then tmpfiles, as installed, applied to the staged root.
if command -v systemd-sysusers >/dev/null && command -v systemd-tmpfiles >/dev/null; then
	root=$tmp/stage
	mkdir -p "$root/etc"
	systemd-sysusers --root="$root" mocapd.conf >"$tmp/su.out" 2>&1
	uid=$(awk -F: '$1 == "mocapd" { print $3 }' "$root/etc/passwd" 2>/dev/null)
	check "systemd-sysusers creates user and group mocapd (uid ${uid:-none}) in an empty root" \
		sh -c "[ -n '$uid' ] && grep -q '^mocapd:' '$root/etc/group'"
	systemd-tmpfiles --root="$root" --create mocapd.conf >"$tmp/tf.out" 2>&1
	rc=$?
	sed 's/^/# tmpfiles: /' "$tmp/tf.out"
	st=$(stat -c '%a %u' "$root/var/lib/mocapd/takes" 2>/dev/null)
	check "systemd-tmpfiles creates /var/lib/mocapd/takes 0750 owned by mocapd (exit $rc, ${st:-missing})" \
		[ "$rc" -eq 0 -a "$st" = "750 $uid" ]
fi
done_testing
