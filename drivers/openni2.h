/*
 * openni2.h - the "openni2" source: OpenNI2 devices and .oni recordings.
 *
 * URL form:  openni2:URI   where URI is a device URI as OpenNI2 lists it
 *            (a PS1080 PrimeSense/Asus sensor, "Dummy" for OpenNI2's own
 *            test device) or the path of a .oni recording (OniFile driver).
 * One device per source. Depth in millimetres (DEPTH_1_MM, or DEPTH_100_UM
 * converted), 640x480 at 30 fps when the device offers it, else its
 * current mode; colour RGB888 when the device has a colour sensor, with
 * depth-to-colour registration and depth/colour sync switched on where
 * the device supports them (openni2_registered() says whether it is).
 * Intrinsics from the stream's field of view.
 *
 * Through OpenNI2's C API (OniCAPI.h; OpenNI.h is C++). OpenNI2 runs its
 * own threads: a new-frame callback on its thread only writes an eventfd,
 * which is the source's fd(); read() (the loop's thread) reads the frames
 * with oniStreamReadFrame() and releases them at once, so nothing of
 * OpenNI2's is held across calls. Capture times: the device's µs timestamps
 * mapped to host time by the least (host - device) over the last 64 frames.
 *
 * Known OpenNI2 2.2 bugs worked around (docs/facts.md): seeking a playback hangs
 * or crashes, so this source never seeks (no rewind, no repeat: playback
 * repeat is switched off and the end of a recording ends the stream); a
 * recording made from the Dummy device plays zero frames (its stream has
 * no cropping property, which the OniFile player needs): a recording that
 * gives no frame within OPENNI2_FIRST_FRAME_MS ends with an error that says
 * so instead of waiting for ever. Found here as well: oniShutdown()
 * segfaults once a Dummy-device stream has run, so close() never calls it
 * (OpenNI2 stays initialised until the process exits).
 *
 * Skeletons: none (NiTE2 support is not built: no NiTE2 headers here);
 * frames carry no skeleton (layout 0): the daemon's tracker fits one.
 * Memory: all buffers at open. One thread (plus OpenNI2's own).
 */
#ifndef MOCAP_OPENNI2_H
#define MOCAP_OPENNI2_H

#include "source.h"

#ifdef __cplusplus
extern "C" {
#endif

#define OPENNI2_FIRST_FRAME_MS 3000

extern const struct source_ops openni2_source_ops;

/* impl: the object openni2_source_ops receive. 1 registered, 0 not. */
int openni2_registered(void *impl);

/* Frames handed out so far (impl as above). */
int64_t openni2_frames(void *impl);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_OPENNI2_H */
