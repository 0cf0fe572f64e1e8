/*
 * camera_msg.c - camera frames and skeletons to and from LCM, no allocation.
 *
 * Encoding fills the generated structs (fixed-size skeleton, borrowed image
 * pointers) and calls the generated _encode() into the caller's buffer.
 * Decoding walks the wire format of lcm_types/camera_frame_t.lcm by hand
 * with LCM's own primitive decoders, because the generated _decode() trusts
 * length fields and mallocs what they say (tests/data/bad-inputs/README.md).
 */
#include "camera_msg.h"

#include <errno.h>
#include <lz4.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include <lcm/lcm_coretypes.h>

#include "mocap_camera_frame_t.h"
#include "mocap_skeleton_t.h"

#if __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "raw depth on the wire is little-endian uint16: port camera_msg.c"
#endif

/* Borrow a const buffer for a generated encoder that only reads it. */
static void *unconst(const void *p)
{
	return (void *)(uintptr_t)p;
}

static int fail(char *why, size_t whylen, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

static int fail(char *why, size_t whylen, const char *fmt, ...)
{
	va_list ap;

	if (why && whylen) {
		va_start(ap, fmt);
		vsnprintf(why, whylen, fmt, ap);
		va_end(ap);
	}
	return -EBADMSG;
}

static void skeleton_to_msg(const struct skeleton *s, mocap_skeleton_t *m)
{
	memset(m->joints, 0, sizeof(m->joints));
	m->layout = (int8_t)s->layout;
	for (int j = 0; j < s->layout && j < SKELETON_MAX_JOINTS; j++) {
		memcpy(m->joints[j].position, s->joint[j].pos,
		       sizeof(m->joints[j].position));
		m->joints[j].state = s->joint[j].state;
		m->joints[j].score = s->joint[j].conf;
		m->joints[j].camera = -1;
	}
}

int skeleton_msg_encode(const struct skeleton *s, int64_t utime,
			int64_t frame, int camera, uint8_t *buf, size_t cap)
{
	mocap_skeleton_t m;

	if (!skeleton_layout_get(s->layout))
		return -EINVAL;
	m.utime = utime;
	m.frame = frame;
	m.camera = (int8_t)camera;
	skeleton_to_msg(s, &m);
	if (cap < SKELETON_MSG_SIZE)
		return -ENOSPC;
	return mocap_skeleton_t_encode(buf, 0, (int)cap, &m);
}

int skeleton_msg_encode_unified(const struct unified_skeleton *u,
				uint8_t *buf, size_t cap)
{
	mocap_skeleton_t m;

	if (!skeleton_layout_get(u->layout))
		return -EINVAL;
	if (cap < SKELETON_MSG_SIZE)
		return -ENOSPC;
	memset(&m, 0, sizeof(m));
	m.utime = u->utime;
	m.frame = u->frame;
	m.layout = (int8_t)u->layout;
	m.camera = -1;
	for (int j = 0; j < u->layout; j++) {
		memcpy(m.joints[j].position, u->joint[j].pos,
		       sizeof(m.joints[j].position));
		m.joints[j].state = u->joint[j].state;
		m.joints[j].score = u->joint[j].score;
		m.joints[j].camera = u->joint[j].camera;
	}
	return mocap_skeleton_t_encode(buf, 0, (int)cap, &m);
}

/* Pixel at the centre of joint j's patch (shared by encoder and decoder),
 * or -1 when the joint does not project in front of the camera. */
static int patch_centre(const struct intrinsics *k, const struct skeleton *s,
			int j, int *u, int *v)
{
	float fu, fv;

	if (j >= s->layout || s->joint[j].state == JOINT_NOT_TRACKED ||
	    camera_project(k, s->joint[j].pos, &fu, &fv) < 0 ||
	    !(fu > -1e6f && fu < 1e6f && fv > -1e6f && fv < 1e6f))
		return -1;
	*u = (int)lrintf(fu);
	*v = (int)lrintf(fv);
	return 0;
}

/* Cut the patches of radius r around every joint (0 outside the image). */
static void cut_patches(const struct camera_frame *f, int r, int16_t *out)
{
	int side = 2 * r + 1;

	memset(out, 0, sizeof(int16_t) * (size_t)(SKELETON_MAX_JOINTS * side *
						    side));
	for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
		int16_t *p = out + j * side * side;
		int u0, v0;

		if (patch_centre(&f->k, &f->skel, j, &u0, &v0) < 0)
			continue;
		for (int dv = -r; dv <= r; dv++) {
			int v = v0 + dv;
			if (v < 0 || v >= f->k.height)
				continue;
			for (int du = -r; du <= r; du++) {
				int u = u0 + du;
				if (u >= 0 && u < f->k.width)
					p[(dv + r) * side + du + r] = (int16_t)
						f->depth[v * f->k.width + u];
			}
		}
	}
}

int camera_msg_encode(const struct camera_frame *f, int flags, uint8_t *buf,
		      size_t cap)
{
	return camera_msg_encode_packed(f, flags & ~CAMERA_MSG_LZ4, NULL, 0,
					buf, cap);
}

/*
 * Compress n bytes of src into scratch at *used. Returns 1 if packed, 0 if
 * it would not shrink (noise: keep it raw, which also keeps the encoded
 * size within the raw bound), -ENOSPC.
 */
static int pack(const void *src, size_t n, uint8_t *scratch, size_t cap,
		size_t *used, uint8_t **out, int32_t *size)
{
	int bound = LZ4_compressBound((int)n), z;

	if (*used + (size_t)bound > cap)
		return -ENOSPC;
	z = LZ4_compress_default(src, (char *)scratch + *used, (int)n, bound);
	if (z <= 0)
		return -ENOSPC;
	if ((size_t)z >= n)
		return 0;
	*out = scratch + *used;
	*size = z;
	*used += (size_t)z;
	return 1;
}

int camera_msg_encode_packed(const struct camera_frame *f, int flags,
			     uint8_t *scratch, size_t scratch_cap,
			     uint8_t *buf, size_t cap)
{
	mocap_camera_frame_t m;
	size_t pixels = (size_t)f->k.width * (size_t)f->k.height, used = 0;
	int lz4 = (flags & CAMERA_MSG_LZ4) && scratch;
	static uint8_t empty[2] __attribute__((aligned(2)));
	int len;

	/* layout 0: no skeleton (a depth-only camera) */
	if (f->camera < 0 || f->camera >= MOCAP_MAX_CAMERAS ||
	    f->k.width < 1 || f->k.width > MOCAP_MAX_WIDTH ||
	    f->k.height < 1 || f->k.height > MOCAP_MAX_HEIGHT ||
	    (f->skel.layout != 0 && !skeleton_layout_get(f->skel.layout)))
		return -EINVAL;
	memset(&m, 0, sizeof(m));
	m.utime = f->utime;
	m.sequence = f->sequence;
	m.camera = (int8_t)f->camera;
	m.fx = f->k.fx;
	m.fy = f->k.fy;
	m.cx = f->k.cx;
	m.cy = f->k.cy;
	m.width = (int16_t)f->k.width;
	m.height = (int16_t)f->k.height;
	m.skeleton.utime = f->utime;
	m.skeleton.frame = f->sequence;
	m.skeleton.camera = (int8_t)f->camera;
	skeleton_to_msg(&f->skel, &m.skeleton);
	m.skeleton_convention = f->skel.convention;
	m.skeleton_confidence = f->skel.confidence;
	m.face = f->face;
	/* empty arrays still need a pointer: the encoder memcpy()s 0 bytes */
	m.depth = m.colour = empty;
	m.patch_depth = (int16_t *)(void *)empty;
	if ((flags & CAMERA_MSG_DEPTH) && f->depth) {
		m.depth_encoding = 1;
		m.depth_size = (int32_t)(pixels * 2);
		m.depth = unconst(f->depth);
		if (lz4) {
			int r = pack(f->depth, pixels * 2, scratch,
				     scratch_cap, &used, &m.depth, &m.depth_size);
			if (r < 0)
				return r;
			if (r)
				m.depth_encoding = 2;
		}
	}
	if ((flags & CAMERA_MSG_COLOUR) && f->colour) {
		m.colour_encoding = 1;
		m.colour_size = (int32_t)(pixels * 3);
		m.colour = unconst(f->colour);
		if (lz4) {
			int r = pack(f->colour, pixels * 3, scratch,
				     scratch_cap, &used, &m.colour, &m.colour_size);
			if (r < 0)
				return r;
			if (r)
				m.colour_encoding = 2;
		}
	}
	if ((flags & CAMERA_MSG_PATCHES) && f->depth && scratch) {
		int r = CAMERA_MSG_PATCH_RADIUS, side = 2 * r + 1;
		size_t n = (size_t)(SKELETON_MAX_JOINTS * side * side);

		/* int16 alignment within the scratch */
		used = (used + 1) & ~(size_t)1;
		if (used + n * 2 > scratch_cap)
			return -ENOSPC;
		m.patch_radius = (int8_t)r;
		m.patch_count = (int32_t)n;
		m.patch_depth = (int16_t *)(void *)(scratch + used);
		cut_patches(f, r, m.patch_depth);
		used += n * 2;
	}
	if ((size_t)mocap_camera_frame_t_encoded_size(&m) > cap)
		return -ENOSPC;
	len = mocap_camera_frame_t_encode(buf, 0, (int)cap, &m);
	return len < 0 ? -ENOSPC : len;
}

/* A read cursor over untrusted bytes. */
struct cursor {
	const uint8_t *buf;
	int pos, len;
	int bad;
};

#define CUR_READ(c, type, ptr)                                              \
	do {                                                                \
		int n_ = __##type##_decode_array((c)->buf, (c)->pos,        \
						 (c)->len - (c)->pos, (ptr), 1); \
		if (n_ < 0)                                                 \
			(c)->bad = 1;                                       \
		else                                                        \
			(c)->pos += n_;                                     \
	} while (0)

static int finite3(const float p[3])
{
	return isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]);
}

/*
 * The skeleton_t body (no fingerprint) at the cursor into *s. in_frame: the
 * skeleton of a camera_frame_t, where layout 0 means none and each joint's
 * score is the tracker's confidence in it, 0..1 (into joint[j].conf).
 */
static int read_skeleton(struct cursor *c, struct skeleton *s, int64_t *utime,
			 int64_t *frame, int *camera, float *score,
			 int8_t *src, int in_frame, char *why, size_t whylen)
{
	int64_t t = 0, fr = 0;
	int8_t layout = 0, cam = 0;

	CUR_READ(c, int64_t, &t);
	CUR_READ(c, int64_t, &fr);
	CUR_READ(c, int8_t, &layout);
	CUR_READ(c, int8_t, &cam);
	if (c->bad)
		return fail(why, whylen, "skeleton: truncated header");
	if (!skeleton_layout_get(layout) && !(in_frame && layout == 0))
		return fail(why, whylen, "skeleton.layout = %d, expected %s",
			    layout, in_frame ? "0 (none), 20 or 25"
					     : "20 or 25");
	if (cam < -1 || cam >= MOCAP_MAX_CAMERAS)
		return fail(why, whylen,
			    "skeleton.camera = %d, expected -1..%d", cam,
			    MOCAP_MAX_CAMERAS - 1);
	memset(s, 0, sizeof(*s));
	s->layout = layout;
	for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
		float p[3] = { 0 }, sc = 0;
		int8_t st = 0, jc = 0;

		for (int k = 0; k < 3; k++)
			CUR_READ(c, float, &p[k]);
		CUR_READ(c, int8_t, &st);
		CUR_READ(c, float, &sc);
		CUR_READ(c, int8_t, &jc);
		if (c->bad)
			return fail(why, whylen, "skeleton: truncated joints");
		if (j >= layout)
			continue;
		if (!finite3(p) || !isfinite(sc))
			return fail(why, whylen,
				    "skeleton.joints[%d]: position or score "
				    "not finite", j);
		if (st < JOINT_NOT_TRACKED || st > JOINT_TRACKED)
			return fail(why, whylen,
				    "skeleton.joints[%d].state = %d, expected "
				    "0, 1 or 2", j, st);
		if (in_frame && !(sc >= 0.0f && sc <= 1.0f))
			return fail(why, whylen,
				    "skeleton.joints[%d].score = %g, expected "
				    "a confidence 0..1", j, (double)sc);
		memcpy(s->joint[j].pos, p, sizeof(p));
		s->joint[j].state = st;
		if (in_frame)
			s->joint[j].conf = sc;
		if (score)
			score[j] = sc;
		if (src)
			src[j] = jc;
	}
	if (utime)
		*utime = t;
	if (frame)
		*frame = fr;
	if (camera)
		*camera = cam;
	return 0;
}

static int check_hash(struct cursor *c, int64_t want, const char *type,
		      char *why, size_t whylen)
{
	int64_t hash = 0;

	CUR_READ(c, int64_t, &hash);
	if (c->bad)
		return fail(why, whylen, "%s: %d bytes, shorter than a "
			    "fingerprint", type, c->len);
	if (hash != want)
		return fail(why, whylen, "%s: fingerprint %016llx, expected "
			    "%016llx", type, (unsigned long long)hash,
			    (unsigned long long)want);
	return 0;
}

int skeleton_msg_decode(const uint8_t *buf, size_t len, struct skeleton *s,
			int64_t *utime, int64_t *frame, int *camera,
			float *score, int8_t *src, char *why, size_t whylen)
{
	struct cursor c = { buf, 0, len > (size_t)INT32_MAX ? 0 : (int)len, 0 };
	int r;

	r = check_hash(&c, __mocap_skeleton_t_get_hash(), "skeleton_t", why,
		       whylen);
	if (r < 0)
		return r;
	return read_skeleton(&c, s, utime, frame, camera, score, src, 0, why,
			     whylen);
}

/* An image field: encoding, size, bytes. Copies or inflates into dst. */
static int read_image(struct cursor *c, const char *name, size_t raw,
		      size_t bound, uint8_t *dst, size_t cap, int *have,
		      char *why, size_t whylen)
{
	int8_t enc = 0;
	int32_t size = 0;

	*have = 0;
	CUR_READ(c, int8_t, &enc);
	CUR_READ(c, int32_t, &size);
	if (c->bad)
		return fail(why, whylen, "%s: truncated size field", name);
	if (size < 0 || (size_t)size > bound)
		return fail(why, whylen, "%s_size = %d, expected 0..%zu", name,
			    size, bound);
	if (size > c->len - c->pos)
		return fail(why, whylen, "%s_size = %d, but only %d bytes "
			    "remain", name, size, c->len - c->pos);
	switch (enc) {
	case 0:
		if (size != 0)
			return fail(why, whylen, "%s_size = %d with encoding 0,"
				    " expected 0", name, size);
		break;
	case 1:
		if ((size_t)size != raw)
			return fail(why, whylen, "%s_size = %d, expected %zu "
				    "for raw width x height", name, size, raw);
		if (dst) {
			if (cap < raw)
				return -ENOSPC;
			memcpy(dst, c->buf + c->pos, raw);
			*have = 1;
		}
		break;
	case 2:
		if (dst) {
			int n;

			if (cap < raw)
				return -ENOSPC;
			n = LZ4_decompress_safe((const char *)c->buf + c->pos,
						(char *)dst, size, (int)raw);
			if (n != (int)raw)
				return fail(why, whylen, "%s: LZ4 data inflates"
					    " to %d bytes, expected %zu", name,
					    n, raw);
			*have = 1;
		}
		break;
	default:
		return fail(why, whylen, "%s_encoding = %d, expected 0, 1 or 2",
			    name, enc);
	}
	c->pos += size;
	return 0;
}

/* Depth image from patches at the cursor: 0 (no reading) elsewhere. */
static void paint_patches(struct cursor *c, int r, uint16_t *depth,
			  const struct camera_frame *f)
{
	int side = 2 * r + 1;

	memset(depth, 0, sizeof(uint16_t) * (size_t)f->k.width *
				 (size_t)f->k.height);
	for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
		int u0, v0;

		if (patch_centre(&f->k, &f->skel, j, &u0, &v0) < 0) {
			c->pos += side * side * 2;
			continue;
		}
		for (int dv = -r; dv <= r; dv++) {
			for (int du = -r; du <= r; du++) {
				int16_t d = 0;
				int u = u0 + du, v = v0 + dv;

				CUR_READ(c, int16_t, &d);
				if (u >= 0 && u < f->k.width && v >= 0 &&
				    v < f->k.height && d > 0)
					depth[v * f->k.width + u] = (uint16_t)d;
			}
		}
	}
}

int camera_msg_decode(const uint8_t *buf, size_t len, struct frame_buf *out,
		      char *why, size_t whylen)
{
	struct cursor c = { buf, 0, len > (size_t)INT32_MAX ? 0 : (int)len, 0 };
	struct camera_frame *f = &out->f;
	int8_t cam = 0, face = 0, radius = 0, conv = 0;
	float conf = 0.0f;
	struct cursor tail;
	int16_t w = 0, h = 0;
	int32_t patches = 0;
	int have, r;
	size_t pixels;

	if (len > CAMERA_MSG_MAX_SIZE)
		return fail(why, whylen, "camera_frame_t: %zu bytes, expected "
			    "at most %d", len, CAMERA_MSG_MAX_SIZE);
	r = check_hash(&c, __mocap_camera_frame_t_get_hash(),
		       "camera_frame_t", why, whylen);
	if (r < 0)
		return r;
	memset(f, 0, sizeof(*f));
	CUR_READ(&c, int64_t, &f->utime);
	CUR_READ(&c, int64_t, &f->sequence);
	CUR_READ(&c, int8_t, &cam);
	CUR_READ(&c, float, &f->k.fx);
	CUR_READ(&c, float, &f->k.fy);
	CUR_READ(&c, float, &f->k.cx);
	CUR_READ(&c, float, &f->k.cy);
	CUR_READ(&c, int16_t, &w);
	CUR_READ(&c, int16_t, &h);
	if (c.bad)
		return fail(why, whylen, "camera_frame_t: truncated header");
	if (cam < 0 || cam >= MOCAP_MAX_CAMERAS)
		return fail(why, whylen, "camera = %d, expected 0..%d", cam,
			    MOCAP_MAX_CAMERAS - 1);
	if (w < 1 || w > MOCAP_MAX_WIDTH || h < 1 || h > MOCAP_MAX_HEIGHT)
		return fail(why, whylen, "width x height = %d x %d, expected "
			    "1..%d x 1..%d", w, h, MOCAP_MAX_WIDTH,
			    MOCAP_MAX_HEIGHT);
	if (!(f->k.fx > 1.0f && f->k.fx < 1e4f && f->k.fy > 1.0f &&
	      f->k.fy < 1e4f && isfinite(f->k.cx) && isfinite(f->k.cy)))
		return fail(why, whylen, "intrinsics fx=%g fy=%g cx=%g cy=%g,"
			    " expected finite focal lengths 1..10000 px",
			    (double)f->k.fx, (double)f->k.fy, (double)f->k.cx,
			    (double)f->k.cy);
	f->camera = cam;
	f->k.width = w;
	f->k.height = h;
	r = read_skeleton(&c, &f->skel, NULL, NULL, NULL, NULL, NULL, 1, why,
			  whylen);
	if (r < 0)
		return r;
	CUR_READ(&c, int8_t, &face);
	if (c.bad)
		return fail(why, whylen, "camera_frame_t: truncated at face");
	if (face < FACE_UNKNOWN || face > FACE_PROFILE)
		return fail(why, whylen, "face = %d, expected -1..2", face);
	f->face = face;
	pixels = (size_t)w * (size_t)h;
	r = read_image(&c, "depth", pixels * 2, CAMERA_MSG_MAX_DEPTH,
		       (uint8_t *)out->depth_buf, out->depth_cap * 2, &have,
		       why, whylen);
	if (r < 0)
		return r;
	f->depth = have ? out->depth_buf : NULL;
	r = read_image(&c, "colour", pixels * 3, CAMERA_MSG_MAX_COLOUR,
		       out->colour_buf, out->colour_cap, &have, why, whylen);
	if (r < 0)
		return r;
	f->colour = have ? out->colour_buf : NULL;
	CUR_READ(&c, int8_t, &radius);
	CUR_READ(&c, int32_t, &patches);
	if (c.bad)
		return fail(why, whylen, "camera_frame_t: truncated at patches");
	if (radius < 0 || radius > CAMERA_MSG_MAX_PATCH_RADIUS)
		return fail(why, whylen, "patch_radius = %d, expected 0..%d",
			    radius, CAMERA_MSG_MAX_PATCH_RADIUS);
	if (patches != 0 &&
	    patches != SKELETON_MAX_JOINTS * (2 * radius + 1) * (2 * radius + 1))
		return fail(why, whylen, "patch_count = %d, expected 0 or %d",
			    patches, SKELETON_MAX_JOINTS * (2 * radius + 1) *
			    (2 * radius + 1));
	/* after the patches: the skeleton's convention and confidence */
	if ((int64_t)patches * 2 + 5 != (int64_t)(c.len - c.pos))
		return fail(why, whylen, "patch_depth: %d bytes remain, "
			    "expected %d (the patches, skeleton_convention and "
			    "skeleton_confidence)", c.len - c.pos,
			    patches * 2 + 5);
	tail = c;
	tail.pos += patches * 2;
	CUR_READ(&tail, int8_t, &conv);
	CUR_READ(&tail, float, &conf);
	if (tail.bad)
		return fail(why, whylen, "camera_frame_t: truncated at "
			    "skeleton_convention");
	if (conv != SKELETON_SENSOR && conv != SKELETON_BODY)
		return fail(why, whylen, "skeleton_convention = %d, expected 0 "
			    "(the sensor's left/right) or 1 (the body's)",
			    conv);
	if (!(conf >= 0.0f && conf <= 1.0f))
		return fail(why, whylen, "skeleton_confidence = %g, expected "
			    "0..1", (double)conf);
	f->skel.convention = conv;
	f->skel.confidence = conf;
	if (patches && !f->depth && out->depth_buf) {
		if (out->depth_cap < pixels)
			return -ENOSPC;
		paint_patches(&c, radius, out->depth_buf, f);
		f->depth = out->depth_buf;
	}
	return 0;
}
