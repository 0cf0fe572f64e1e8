#!/bin/bash
# test_install.sh - make install honours PREFIX and DESTDIR: binaries, the
# face image, the LCM types, the commented default config, the unit (with
# PREFIX substituted), udev rules, sysusers and tmpfiles entries; and the
# staged daemon accepts the staged config.
cd "$(dirname "$0")/../.."
. tests/lib.sh
stage=$(mktemp -d)
make -s install BUILD="$BUILD" SAN="${SAN:-}" PREFIX=/opt/mocap DESTDIR="$stage" >"$stage.log" 2>&1
check "make install PREFIX=/opt/mocap DESTDIR=... succeeds" [ "$?" -eq 0 ]
for f in opt/mocap/bin/mocapd opt/mocap/bin/mocapctl opt/mocap/bin/mocap-watch \
	opt/mocap/bin/mocap-sim opt/mocap/share/mocapd/face.ppm \
	opt/mocap/share/mocapd/lcm_types/skeleton_t.lcm etc/mocapd/mocapd.conf \
	lib/systemd/system/mocapd.service lib/udev/rules.d/60-mocapd.rules \
	usr/lib/sysusers.d/mocapd.conf usr/lib/tmpfiles.d/mocapd.conf; do
	check "installed $f" [ -e "$stage/$f" ]
done
check "the unit runs the binary under PREFIX" \
	grep -q '^ExecStart=/opt/mocap/bin/mocapd ' "$stage/lib/systemd/system/mocapd.service"
check "the staged mocapd accepts the staged default config" \
	"$stage/opt/mocap/bin/mocapd" --check-config --config "$stage/etc/mocapd/mocapd.conf"
check "nothing was installed outside DESTDIR (no /opt/mocap)" [ ! -e /opt/mocap ]
rm -rf "$stage" "$stage.log"
# the install rebuilt the simulator for PREFIX=/opt/mocap: put it back
make -s BUILD="$BUILD" SAN="${SAN:-}" all >/dev/null 2>&1
done_testing
