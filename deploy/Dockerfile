# The relight binary in a small image, for deploy/kubernetes/. Build from the repository root:
#   docker build -f deploy/Dockerfile -t relight:latest .
FROM rust:1.85-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin relight

FROM debian:bookworm-slim
COPY --from=build /src/target/release/relight /usr/local/bin/relight
ENTRYPOINT ["relight"]
