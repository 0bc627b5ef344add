# A Ray cluster of your own machines for agents.sweep and mdep sweep (docs/sweeps.md):
#   ray up configs/ray/cluster.yaml          # installs and starts Ray on every machine over SSH
#   ray attach configs/ray/cluster.yaml      # a shell on the head node, then run the sweep there:
#     cd mdep-env && python -m agents.sweep --config configs/sweeps/ppo_seeds.yaml --address auto --out /shared/sweeps/ppo_seeds
#   ray down configs/ray/cluster.yaml
# Cloud providers (aws, gcp, azure) use the same keys with their own provider section; on Kubernetes
# use KubeRay instead (docs/sweeps.md). Checked against Ray 2.61's cluster schema, not run here.
cluster_name: mdep

provider:
  type: local
  head_ip: head.example.org               # replace with your machines
  worker_ips: [worker1.example.org, worker2.example.org]

auth:
  ssh_user: ubuntu
  ssh_private_key: ~/.ssh/id_ed25519

# a fixed set of machines (the local provider starts every worker_ips machine)
max_workers: 2
upscaling_speed: 1.0
idle_timeout_minutes: 5

# the checkout on this machine is copied to ~/mdep-env on every node
file_mounts:
  "~/mdep-env": "."
rsync_exclude: [".venv", "runs", "out", "**/__pycache__"]

# every node needs the same Python packages as the driver: torch, mdep-env with its ray extra
setup_commands:
  - python3 -m venv ~/venv
  - ~/venv/bin/pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu
  - ~/venv/bin/pip install -e ~/mdep-env[ray]

head_start_ray_commands:
  - ~/venv/bin/ray stop
  - ulimit -n 65536; ~/venv/bin/ray start --head --port=6379 --autoscaling-config=~/ray_bootstrap_config.yaml
worker_start_ray_commands:
  - ~/venv/bin/ray stop
  - ulimit -n 65536; ~/venv/bin/ray start --address=$RAY_HEAD_IP:6379
