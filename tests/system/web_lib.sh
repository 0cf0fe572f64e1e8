# web_lib.sh - shared by the mocap-web tests (sourced after tests/lib.sh,
# inside the test's private network namespace).
# Debian's python3 (PATH may hold another without Debian's modules)
DPY=/usr/bin/python3
WEB_PORT=18080
# The page's rate is a claim of the normal build: under ASan+UBSan
# (make asan) mocapd runs several times slower, the stream must still flow.
if [ -z "${SAN:-}" ]; then MIN_RATE=25 MIN_FPS=20; else MIN_RATE=4 MIN_FPS=3; fi
export MIN_FPS
CDP_PORT=19222
need_chromium() {
	command -v chromium >/dev/null ||
		skip "Debian's chromium missing (make deps installs it)"
	$DPY -c 'import PIL' 2>/dev/null ||
		skip "python3-pil missing (make deps installs python3-matplotlib, which brings it)"
}
# A light simulated rig (160x120 depth, no face detection) that keeps its
# 30 Hz on a loaded machine: the page's rate is what is measured here.
web_sim_conf() { # web_sim_conf FILE
	printf '[mocapd]\nsource = sim\nlcm_url = %s\n[sim]\nwidth = 160\nheight = 120\n[fusion]\nface_detection = 0\n' \
		"$LCM_TEST_URL" >"$1"
}
wait_http() { # wait_http URL: until it answers (10 s)
	for _ in $(seq 1 100); do
		curl -s -o /dev/null "$1" && return 0
		sleep 0.1
	done
	return 1
}
start_chromium() { # start_chromium URL PROFILE_DIR: sets chrome_pid
	chromium --headless=new --no-sandbox --disable-gpu --hide-scrollbars \
		--no-first-run --disable-extensions --mute-audio \
		--disable-background-timer-throttling --disable-renderer-backgrounding \
		--window-size=1280,800 --force-device-scale-factor=1 \
		--remote-debugging-port=$CDP_PORT --user-data-dir="$2" "$1" \
		>/dev/null 2>&1 &
	chrome_pid=$!
}
rval() { sed -n "s/^result $1=//p" "$2" | tail -n 1; }
