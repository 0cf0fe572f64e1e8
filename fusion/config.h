// config.h - what the [fusion] configuration (config.cpp: fusion.h's
// fusion_config_* entry points) shares with the pipeline. Internal C++
// header.
#ifndef MOCAP_FUSION_CONFIG_H
#define MOCAP_FUSION_CONFIG_H

namespace mocap {

// face_lookahead's upper bound: framesets held for the face test.
constexpr int kMaxFaceLookahead = 8;

}  // namespace mocap

#endif  // MOCAP_FUSION_CONFIG_H
