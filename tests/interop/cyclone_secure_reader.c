/* A Cyclone DDS reader with an SROS2 enclave: takes COUNT std_msgs/Float64
 * samples of TOPIC within SECONDS and prints each on a line; exit 0 when it got
 * them all. Built and run by cyclone_secure_reader.sh (Debian's Cyclone DDS
 * 0.10, whose libddsc0debian ships the builtin security plugins).
 *   usage: reader DOMAIN TOPIC ENCLAVE_DIR COUNT SECONDS */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "dds/dds.h"
#include "Float64.h"

static void file_prop(dds_qos_t *qos, const char *name, const char *dir, const char *file)
{
  char value[4096];
  snprintf(value, sizeof value, "file:%s/%s", dir, file);
  dds_qset_prop(qos, name, value);
}

int main(int argc, char **argv)
{
  if (argc != 6) {
    fprintf(stderr, "usage: %s DOMAIN TOPIC ENCLAVE_DIR COUNT SECONDS\n", argv[0]);
    return 64;
  }
  dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const char *topic_name = argv[2], *enclave = argv[3];
  int wanted = atoi(argv[4]), seconds = atoi(argv[5]);
  if (wanted <= 0 || seconds <= 0) {
    fprintf(stderr, "COUNT and SECONDS must be positive numbers\n");
    return 64;
  }

  dds_qos_t *pqos = dds_create_qos();
  dds_qset_prop(pqos, "dds.sec.auth.library.path", "dds_security_auth");
  dds_qset_prop(pqos, "dds.sec.auth.library.init", "init_authentication");
  dds_qset_prop(pqos, "dds.sec.auth.library.finalize", "finalize_authentication");
  dds_qset_prop(pqos, "dds.sec.crypto.library.path", "dds_security_crypto");
  dds_qset_prop(pqos, "dds.sec.crypto.library.init", "init_crypto");
  dds_qset_prop(pqos, "dds.sec.crypto.library.finalize", "finalize_crypto");
  dds_qset_prop(pqos, "dds.sec.access.library.path", "dds_security_ac");
  dds_qset_prop(pqos, "dds.sec.access.library.init", "init_access_control");
  dds_qset_prop(pqos, "dds.sec.access.library.finalize", "finalize_access_control");
  file_prop(pqos, "dds.sec.auth.identity_ca", enclave, "identity_ca.cert.pem");
  file_prop(pqos, "dds.sec.auth.identity_certificate", enclave, "cert.pem");
  file_prop(pqos, "dds.sec.auth.private_key", enclave, "key.pem");
  file_prop(pqos, "dds.sec.access.permissions_ca", enclave, "permissions_ca.cert.pem");
  file_prop(pqos, "dds.sec.access.governance", enclave, "governance.p7s");
  file_prop(pqos, "dds.sec.access.permissions", enclave, "permissions.p7s");

  dds_entity_t participant = dds_create_participant(domain, pqos, NULL);
  dds_delete_qos(pqos);
  if (participant < 0) {
    fprintf(stderr, "cyclone reader: no secured participant: %s\n", dds_strretcode(-participant));
    return 1;
  }
  dds_entity_t topic = dds_create_topic(participant, &std_msgs_msg_dds__Float64__desc, topic_name, NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "cyclone reader: topic %s: %s\n", topic_name, dds_strretcode(-topic));
    return 1;
  }
  dds_qos_t *rqos = dds_create_qos();
  dds_qset_reliability(rqos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_entity_t reader = dds_create_reader(participant, topic, rqos, NULL);
  dds_delete_qos(rqos);
  if (reader < 0) {
    fprintf(stderr, "cyclone reader: reader: %s\n", dds_strretcode(-reader));
    return 1;
  }

  int got = 0;
  dds_time_t deadline = dds_time() + DDS_SECS(seconds);
  while (got < wanted && dds_time() < deadline) {
    void *samples[1] = {NULL};
    dds_sample_info_t infos[1];
    dds_return_t n = dds_take(reader, samples, infos, 1, 1);
    if (n > 0 && infos[0].valid_data) {
      printf("%.17g\n", ((std_msgs_msg_dds__Float64_ *)samples[0])->data);
      fflush(stdout);
      got++;
    }
    if (n > 0)
      dds_return_loan(reader, samples, n);
    else if (n < 0) {
      fprintf(stderr, "cyclone reader: take: %s\n", dds_strretcode(-n));
      break;
    } else
      dds_sleepfor(DDS_MSECS(10));
  }
  dds_delete(participant);
  fprintf(stderr, "cyclone reader: %d of %d samples\n", got, wanted);
  return got == wanted ? 0 : 1;
}
