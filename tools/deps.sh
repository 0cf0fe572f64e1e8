#!/bin/sh
# deps.sh - install the Debian packages mocapd needs that are missing, and
# only those. Run as root (make deps). Python's LCM client comes from PyPI.
set -e
PKGS="build-essential pkg-config liblcm-dev liblcm-bin libglib2.0-dev
libinih-dev libsystemd-dev libeigen3-dev libopencv-dev opencv-data opencv-doc
clang-14 libclang-rt-14-dev
libflann-dev liblz4-dev libgpiod-dev gpiod libusb-1.0-0-dev libfreenect-dev
libfreenect-bin libopenni2-dev openni2-utils libsodium-dev iproute2 util-linux
systemd liblo-dev blender godot3-server mono-mcs mono-runtime
python3 python3-pip
libwebsockets-dev chromium curl python3-matplotlib python3-numpy python3-pil"
missing=""
for p in $PKGS; do
	s=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
	case "$s" in *"install ok installed"*) ;; *) missing="$missing $p" ;; esac
done
if [ -n "$missing" ]; then
	echo "deps: installing$missing"
	if [ "$(id -u)" -ne 0 ]; then
		echo "deps: missing packages and not root: run 'make deps' as root" >&2
		exit 1
	fi
	apt-get update -qq
	DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing
else
	echo "deps: all Debian packages present"
fi
# LCM's Python client (tests read recordings with its EventLog).
if ! python3 -c 'import lcm' 2>/dev/null; then
	echo "deps: pip install lcm"
	python3 -m pip install -q lcm 2>/dev/null ||
		python3 -m pip install -q --break-system-packages lcm
fi
# python-osc: the independent OSC receiver the VMC tests decode with.
if ! python3 -c 'import pythonosc' 2>/dev/null; then
	echo "deps: pip install python-osc"
	python3 -m pip install -q python-osc 2>/dev/null ||
		python3 -m pip install -q --break-system-packages python-osc
fi
