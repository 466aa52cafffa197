# vsearch's image, in two stages: a builder that builds every service and the launcher with
# tools/setup.sh on Debian 12 (the same packages and build as a machine set up by hand), and a
# runtime image with only the executables, deploy/ and the Debian packages of their shared
# libraries; run by deploy/docker/docker-compose*.yml. Build from the repository root:
#   docker build -f deploy/docker/Dockerfile -t vsearch:latest .     (or podman build, the same)
# (or docker-compose -f deploy/docker/docker-compose.yml build). No tests are built or run here.

# ---- builder: compilers, -dev packages, the source tree and build/ (thrown away) ----
FROM debian:bookworm AS builder
# So that tools/deploy/check.sh can find this stage's older images (untagged) and remove them.
LABEL vsearch.stage=builder

ARG DEBIAN_FRONTEND=noninteractive
WORKDIR /opt/vsearch
# The source tree (.dockerignore keeps build*/, out/, .git and deploy/pki out). The tree's path is
# fixed: the build compiles /opt/vsearch/deploy in as the default place of the QoS profiles,
# scenes and robot descriptions, so the runtime stage keeps deploy/ at the same path.
COPY . /opt/vsearch

# tools/setup.sh installs its PACKAGES (apt, as root here) and builds build/. Only the launcher's
# target (it depends on every service) is built: no tests, no benchmarks. No ccache in the image.
ARG VSEARCH_JOBS=""
ARG VSEARCH_BUILD_TYPE=Release
RUN VSEARCH_JOBS="${VSEARCH_JOBS:-$(nproc)}" VSEARCH_BUILD_TYPE="${VSEARCH_BUILD_TYPE}" \
    VSEARCH_TARGETS=vsearch CCACHE_DISABLE=1 tools/setup.sh

# The runtime stage's packages, derived here, not kept by hand: ldd on every executable it
# carries, then the package of each library (dpkg -S). fast-discovery-server (fastdds-tools) is
# not built here but docker-compose.discovery-server.yml runs it, so its package is listed too.
RUN tools/deploy/runtime_packages.sh build/bin/* /usr/bin/fast-discovery-server > build/runtime-packages.txt \
 && echo "runtime packages: $(wc -l < build/runtime-packages.txt)" && cat build/runtime-packages.txt

# ---- runtime: what the containers run, nothing to build with ----
FROM debian:bookworm

ARG DEBIAN_FRONTEND=noninteractive
COPY --from=builder /opt/vsearch/build/runtime-packages.txt /opt/vsearch/runtime-packages.txt
RUN apt-get update -qq \
 && xargs -a /opt/vsearch/runtime-packages.txt apt-get install -y -qq --no-install-recommends \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/*

# The executables at the builder's path (build/bin: the launcher starts the services from its own
# folder, and its recorder is `vsearch record`), and deploy/ (QoS profiles, scenes, robots) at
# the path compiled in. The object photos (../shared/data) are not in the image: only
# `vsearch search` reads them (--object-image), and the compose files run `vsearch explore`.
COPY --from=builder /opt/vsearch/build/bin /opt/vsearch/build/bin
COPY --from=builder /opt/vsearch/deploy /opt/vsearch/deploy
# Fails the build if a library is missing (the package list above would be incomplete).
RUN for f in /opt/vsearch/build/bin/* /usr/bin/fast-discovery-server; do \
      if ldd "$f" | grep 'not found'; then echo "$f: libraries missing" >&2; exit 1; fi; \
    done

WORKDIR /opt/vsearch
ENV PATH=/opt/vsearch/build/bin:${PATH}
# The compose files give each container its command; alone the image shows the launcher's help.
CMD ["vsearch", "--help"]
