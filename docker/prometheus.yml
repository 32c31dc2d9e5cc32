# Prometheus scraping footfall in docker/compose.yaml (the footfall service's --metrics port).
global:
  scrape_interval: 5s
  evaluation_interval: 5s
scrape_configs:
  - job_name: footfall
    static_configs:
      - targets: ['footfall:9464']
