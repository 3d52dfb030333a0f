# The relight binary in a small image, for deploy/kubernetes/. Build from the repository root:
#   docker build -f deploy/Dockerfile -t relight:latest .
FROM rust:1.85-bookworm AS build
# Inside the repository cargo builds for the CPU that builds (.cargo/config.toml); the image
# runs on whatever nodes the cluster has, so it is built for x86-64-v3 (AVX2, FMA: Intel
# Haswell and AMD Zen on), the same pixels. A node without them refuses with one line; for
# older ones: --build-arg RUSTFLAGS="-C target-cpu=x86-64".
ARG RUSTFLAGS="-C target-cpu=x86-64-v3"
ENV RUSTFLAGS=${RUSTFLAGS}
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin relight

FROM debian:bookworm-slim
COPY --from=build /src/target/release/relight /usr/local/bin/relight
ENTRYPOINT ["relight"]
