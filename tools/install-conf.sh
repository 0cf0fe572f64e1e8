#!/bin/sh
# install-conf.sh DESTDIR SRC - install a default configuration (SRC's name
# under DESTDIR/etc/mocapd: mocapd.conf, mocap-web.conf) the way
# dpkg treats a conffile: DESTDIR/etc/mocapd/mocapd.conf is written only
# when absent. When it exists and differs from SRC (someone edited it, or
# it is an older default), it is kept as it is and SRC goes beside it as
# mocapd.conf.dist, and this says so; when it equals SRC nothing changes
# (a stale mocapd.conf.dist is removed). Called by `make install`.
set -eu
if [ $# -ne 2 ]; then
	echo "usage: $0 DESTDIR SRC" >&2
	exit 2
fi
dir=$1/etc/mocapd
dst=$dir/$(basename "$2")
install -d "$dir"
if [ ! -e "$dst" ] && [ ! -L "$dst" ]; then
	install -m 0644 "$2" "$dst"
	echo "install-conf: installed $dst"
elif cmp -s "$2" "$dst"; then
	rm -f "$dst.dist"
	echo "install-conf: $dst is the default already, left as it is"
else
	install -m 0644 "$2" "$dst.dist"
	echo "install-conf: $dst differs from the new default: kept as it is;" \
		"the new default is $dst.dist (diff -u $dst $dst.dist)"
fi
