# armtwin's images, from the repository root:
#   docker build -f docker/Dockerfile --target test    -t armtwin:test .
#   docker build -f docker/Dockerfile --target runtime -t armtwin:runtime .
# (podman here: podman build --isolation chroot --network host ...; see
# docker/test-in-container.sh). Stages:
#   deps     Debian 12 and the packages of scripts/install-deps.sh: changes
#            only when that script does, so a code change reinstalls nothing;
#   build    the project in Release with its tests (portable code by default:
#            ARMTWIN_NATIVE=OFF, the image may run on another CPU);
#   test     runs the whole ctest suite (its default command);
#   runtime  slim: the service binaries, the QoS profiles, configs,
#            scenarios, models and the run/report scripts, and only the
#            shared libraries and Python packages they need, and the Fast
#            DDS Discovery Server (fast-discovery-server, fastdds-tools).

ARG BASE=debian:bookworm

FROM ${BASE} AS deps
ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh

FROM deps AS build
# Marks this stage's images, so that test-in-container.sh can prune the
# stale ones (untagged, no longer under a test image) and nothing else.
LABEL org.armtwin.stage=build
ARG ARMTWIN_NATIVE=OFF
ARG JOBS=2
WORKDIR /src/armtwin
COPY . .
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DARMTWIN_BUILD_TESTS=ON -DARMTWIN_NATIVE=${ARMTWIN_NATIVE} \
 && cmake --build build -j${JOBS}

FROM build AS test
ENV JOBS=2
# The suite's DDS tests use shared memory: run with --shm-size 256m or more.
CMD ["sh", "-c", "ctest --test-dir build -j${JOBS} --output-on-failure"]

FROM ${BASE} AS runtime
ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh
# The Fast DDS Discovery Server, fast-discovery-server (Debian's fastdds-tools,
# 148 kB: it needs nothing the services do not), for the fleet's discovery
# service (docker/compose.discovery.yaml). A layer of its own, so that the
# packages above stay cached; apt-get clean keeps apt's caches out of it.
RUN apt-get update -q && apt-get install -y -q --no-install-recommends fastdds-tools \
 && apt-get clean && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/armtwin
COPY --from=build /src/armtwin/build/bin/twin_service /src/armtwin/build/bin/disturbance_service \
     /src/armtwin/build/bin/agent_service /src/armtwin/build/bin/twinctl /src/armtwin/build/bin/arm_sim \
     /src/armtwin/build/bin/twin_view bin/
COPY --from=build /src/armtwin/build/share/armtwin/armtwin_qos.xml share/armtwin/
COPY --from=build /src/armtwin/build/share/armtwin/twin_view share/armtwin/twin_view/
COPY config config/
COPY configs configs/
COPY scenarios scenarios/
COPY models models/
COPY scripts/run.sh scripts/report.py scripts/training-cost.py scripts/make-pki.sh scripts/
# What run.sh and report.py share with the other scripts (process stop, results files).
COPY scripts/lib scripts/lib/
COPY scripts/armtwin_tools scripts/armtwin_tools/
ENV PATH=/opt/armtwin/bin:/opt/armtwin/scripts:${PATH}
# The commit the image was built from, for the report (there is no .git in
# the image); last, so that a new commit rebuilds nothing else.
ARG ARMTWIN_COMMIT=unknown
ENV ARMTWIN_COMMIT=${ARMTWIN_COMMIT}
# Every service is its own container; the default is the twin.
CMD ["twin_service", "--mode", "lockstep"]
