// Boids (paper §5.4 and Appendix E; the rules of docs/REPRODUCTION.md §25): one simulation
// step of a flock of 40 boids. A simulation program (compiler/LANGUAGE.md): each lane is one
// boid of one flock, at fragCoord = (boid + 0.5, flock + 0.5); iChannel0 holds the states of
// all flocks, texel (boid, flock) = (position.xy, velocity.xy); iTimeDelta is the step length
// in seconds: a fine step is 1/120 s, a coarse step of multiplier m is m/120 s. fragColor is
// the boid's state after the step. The world is [-96, 96] x [-64, 64].

const int kBoids = 40;
const float kMaxSpeed = 25.0;
const float kMaxForce = 0.5;
const float kBorder = 10.0;           // a wall pushes within this distance
const float kFriendRadius2 = 225.0;   // neighbours (cohesion, alignment) within 15
const float kCloseRadius2 = 400.0;    // repulsion within 20
const float kCloseRadius = 20.0;

// v shortened to at most max_length.
vec2 limit(vec2 v, float max_length) {
  float l = length(v);
  return l > max_length ? v * (max_length / l) : v;
}

// Reynolds' steering: the force that turns velocity v towards `desired` at full speed,
// at most kMaxForce; none when there is no desired direction.
vec2 steer(vec2 desired, vec2 v) {
  float l = length(desired);
  return l > 0.0 ? limit(desired * (kMaxSpeed / l) - v, kMaxForce) : vec2(0.0);
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  ivec2 me = ivec2(fragCoord);
  vec4 self = texelFetch(iChannel0, me, 0);
  vec2 p = self.xy;
  vec2 v = self.zw;

  vec2 position_sum = vec2(0.0);
  vec2 velocity_sum = vec2(0.0);
  float friends = 0.0;
  vec2 repulsion = vec2(0.0);
  float close = 0.0;
  // Every neighbour's interaction is traced, as the paper's boids trace is (an accumulating
  // loop would otherwise be iterative and keep only its last iteration, Appendix A).
#pragma shadetrace loop_class plain
  for (int j = 0; j < kBoids; ++j) {
    vec4 other = texelFetch(iChannel0, ivec2(j, me.y), 0);
    vec2 d = p - other.xy;
    float d2 = dot(d, d);
    bool not_me = j != me.x;
    if (d2 < kFriendRadius2 && not_me) {
      position_sum += other.xy;
      velocity_sum += other.zw;
      friends += 1.0;
    }
    if (d2 < kCloseRadius2 && not_me) {
      float dn = max(sqrt(d2), 1e-4);
      repulsion += 3.0 * d * (1.0 / dn) * (1.0 / dn - 1.0 / kCloseRadius);
      close += 1.0;
    }
  }

  vec2 cohesion = vec2(0.0);
  vec2 alignment = vec2(0.0);
  if (friends > 0.5) {
    cohesion = steer(position_sum / friends - p, v);
    alignment = steer(velocity_sum / friends, v);
  }
  vec2 separation = close > 0.5 ? steer(repulsion, v) : vec2(0.0);

  vec2 wall = vec2(0.0);
  float left = p.x + 96.0;
  float bottom = p.y + 64.0;
  float right = 96.0 - p.x;
  float top = 64.0 - p.y;
  if (left < kBorder) wall.x += (left - kBorder) * (left - kBorder);
  if (bottom < kBorder) wall.y += (bottom - kBorder) * (bottom - kBorder);
  if (right < kBorder) wall.x -= (right - kBorder) * (right - kBorder);
  if (top < kBorder) wall.y -= (top - kBorder) * (top - kBorder);
  vec2 border = steer(wall, v);

  vec2 acceleration = limit(cohesion + 2.0 * separation + alignment + 10.0 * border, kMaxForce);
  vec2 velocity = limit(v + acceleration, kMaxSpeed);
  fragColor = vec4(p + velocity * iTimeDelta, velocity);
}
