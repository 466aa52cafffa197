# vsearch's image: every service and the launcher, built by tools/setup.sh on Debian 12 (the same
# packages and build as a machine set up by hand); run by deploy/docker/docker-compose*.yml.
# Build from the repository root: docker build -f deploy/docker/Dockerfile -t vsearch .
# (or docker-compose -f deploy/docker/docker-compose.yml build). No tests are built or run here.
FROM debian:bookworm

ARG DEBIAN_FRONTEND=noninteractive
WORKDIR /opt/vsearch
# The source tree (.dockerignore keeps build*/, out/, .git and deploy/pki out). The tree's path is
# fixed: the build compiles /opt/vsearch/deploy in as the default place of the QoS profiles,
# scenes and robot descriptions.
COPY . /opt/vsearch

# tools/setup.sh installs its PACKAGES (apt, as root here) and builds build/. Only the launcher's
# target (it depends on every service) is built: no tests, no benchmarks. No ccache in the image;
# the object files go once linked (the executables are all the containers run).
ARG VSEARCH_JOBS=""
ARG VSEARCH_BUILD_TYPE=Release
RUN VSEARCH_JOBS="${VSEARCH_JOBS:-$(nproc)}" VSEARCH_BUILD_TYPE="${VSEARCH_BUILD_TYPE}" \
    VSEARCH_TARGETS=vsearch CCACHE_DISABLE=1 tools/setup.sh \
 && rm -rf /var/lib/apt/lists/* \
 && find build -name '*.o' -delete

ENV PATH=/opt/vsearch/build/bin:${PATH}
# The compose files give each container its command; alone the image shows the launcher's help.
CMD ["vsearch", "--help"]
