# The containerised axlewatch demo on PostgreSQL:  cp .env.example .env && docker compose up
# Backend http://localhost:8000/docs, dashboard http://localhost:8050.
# Queue mode (Redis Streams + `axlewatch process` workers):
#   AXLEWATCH_PROCESSING=queue docker compose --profile queue up

x-axlewatch: &axlewatch
  build: .
  image: axlewatch:latest
  restart: unless-stopped
  env_file: .env
  environment: &axlewatch-env
    AXLEWATCH_DATABASE_URL: postgresql+psycopg://${POSTGRES_USER:-axlewatch}:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD in .env}@postgres:5432/${POSTGRES_DB:-axlewatch}
    AXLEWATCH_REDIS_URL: redis://redis:6379/0
    AXLEWATCH_PROCESSING: ${AXLEWATCH_PROCESSING:-inline}

services:
  postgres:
    image: postgres:15-bookworm
    restart: unless-stopped
    environment:
      POSTGRES_USER: ${POSTGRES_USER:-axlewatch}
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD in .env}
      POSTGRES_DB: ${POSTGRES_DB:-axlewatch}
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U $${POSTGRES_USER} -d $${POSTGRES_DB}"]
      interval: 5s
      timeout: 3s
      retries: 20

  redis:
    image: redis:7-bookworm
    restart: unless-stopped
    profiles: ["queue"]
    command: ["redis-server", "--appendonly", "yes"]
    volumes:
      - redisdata:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 20

  backend:
    <<: *axlewatch
    # `serve` applies the migrations (alembic upgrade head) before it listens.
    command: ["sh", "-c", "axlewatch keys ensure --role admin --name compose-admin --secret \"$$AXLEWATCH_ADMIN_KEY\" && axlewatch keys ensure --role ingest --name compose-worker --secret \"$$AXLEWATCH_INGEST_KEY\" && axlewatch keys ensure --role read --name compose-dashboard --secret \"$$AXLEWATCH_READ_KEY\" && exec axlewatch serve --host 0.0.0.0 --port 8000"]
    ports:
      - "8000:8000"
    depends_on:
      postgres:
        condition: service_healthy

  process:
    <<: *axlewatch
    profiles: ["queue"]
    command: ["process"]
    environment:
      <<: *axlewatch-env
      AXLEWATCH_HEALTH_PATH: ""
    healthcheck:
      disable: true
    deploy:
      replicas: 2
    depends_on:
      postgres:
        condition: service_healthy
      redis:
        condition: service_healthy
      backend:
        condition: service_healthy

  dashboard:
    <<: *axlewatch
    command: ["sh", "-c", "exec axlewatch dashboard --host 0.0.0.0 --port 8050 --backend http://backend:8000 --api-key \"$$AXLEWATCH_READ_KEY\""]
    environment:
      <<: *axlewatch-env
      AXLEWATCH_HEALTH_PORT: "8050"
      AXLEWATCH_HEALTH_PATH: "/"
    ports:
      - "8050:8050"
    depends_on:
      backend:
        condition: service_healthy

  worker:
    <<: *axlewatch
    command: ["sh", "-c", "exec axlewatch worker --backend http://backend:8000 --api-key \"$$AXLEWATCH_INGEST_KEY\" demo"]
    healthcheck:
      disable: true
    depends_on:
      backend:
        condition: service_healthy

volumes:
  pgdata:
  redisdata:
