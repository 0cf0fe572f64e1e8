#!/bin/bash
# test_install.sh - make install honours PREFIX and DESTDIR: binaries, the
# face image, the LCM types, the commented default config, the unit (with
# PREFIX substituted), udev rules, sysusers and tmpfiles entries, every
# document; the staged daemon accepts the staged config. Like a Debian
# package: a second install never overwrites an edited config (the new
# default goes beside it as mocapd.conf.dist, and the install says so);
# no document refers to anything outside the repository.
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
doc=$stage/opt/mocap/share/doc/mocapd
for d in README.md docs/*.md; do
	check "installed doc $d" cmp -s "$d" "$doc/$d"
done
# Nothing a document points to lies outside the repository.
out=$(grep -n -E '\.\./|/work/|shared/(design|bad-inputs)|FACTS\.md|STYLE\.md|ARCHITECTURE\.md' README.md docs/*.md)
check "no document refers outside the repository${out:+: $out}" [ -z "$out" ]
missing=""
for f in $(grep -o -h -E '\]\([^)#]+' README.md docs/*.md | sed 's/^](//' | grep -v '://' | sort -u); do
	[ -e "$f" ] || [ -e "docs/$f" ] || missing="$missing $f"
done
check "every relative link resolves in the repository${missing:+ (missing:$missing)}" [ -z "$missing" ]
conf=$stage/etc/mocapd/mocapd.conf
check "the first install wrote the default config" cmp -s etc/mocapd.conf "$conf"
check "... and no mocapd.conf.dist" [ ! -e "$conf.dist" ]
make -s install BUILD="$BUILD" SAN="${SAN:-}" PREFIX=/opt/mocap DESTDIR="$stage" >"$stage.log" 2>&1
check "a second install over an unedited config leaves it be (no .dist)" \
	bash -c 'cmp -s etc/mocapd.conf "$0" && [ ! -e "$0.dist" ]' "$conf"
printf '\n[mocapd]\n# edited on site\n' >>"$conf"
cp "$conf" "$stage/edited"
make -s install BUILD="$BUILD" SAN="${SAN:-}" PREFIX=/opt/mocap DESTDIR="$stage" >"$stage.log" 2>&1
check "an install over an edited config exits 0" [ "$?" -eq 0 ]
check "... keeps the edited mocapd.conf byte for byte" cmp -s "$stage/edited" "$conf"
check "... puts the new default beside it as mocapd.conf.dist" cmp -s etc/mocapd.conf "$conf.dist"
check "... and says so: $(grep -m1 'mocapd.conf.dist' "$stage.log")" \
	grep -q 'differs from the new default: kept.*mocapd.conf.dist' "$stage.log"
rm -rf "$stage" "$stage.log"
# the install rebuilt the simulator for PREFIX=/opt/mocap: put it back
make -s BUILD="$BUILD" SAN="${SAN:-}" all >/dev/null 2>&1
done_testing
